# @package _global_
# The paper's counts (METHOD.md sections 4, 5, 7); sized for a GPU machine.
data:
  prepare:
    counts:
      mug: {train: 64, test: 16}  # 64 training shapes; Table 2/3: 16 test mugs
      bowl: {train: 0, test: 65}
      bottle: {train: 0, test: 35}
      can: {train: 0, test: 16}
      box: {train: 0, test: 16}
      bag: {train: 0, test: 23}
      headphones: {train: 0, test: 22}
      prim_cylinder: {train: 32, test: 0}
      prim_cuboid: {train: 32, test: 0}
  sdf:
    num_samples: 500000  # DeepSDF: 500k per mesh
