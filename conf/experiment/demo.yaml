# @package _global_
# The default run: CPU-sized, the whole pipeline finishes on 2 cores.
data:
  prepare:
    counts:
      mug: {train: 12, test: 8}
      bowl: {train: 0, test: 6}
      bottle: {train: 0, test: 6}
      can: {train: 0, test: 4}
      box: {train: 0, test: 4}
      bag: {train: 0, test: 6}
      headphones: {train: 0, test: 6}
      prim_cylinder: {train: 8, test: 0}
      prim_cuboid: {train: 8, test: 0}
  sdf:
    num_samples: 100000
