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
align:  # Table 1 on 2 cores: 3 categories x 2 repetitions, about 1 minute each
  shapes_per_category: 6
  repeats: 2
  max_samples_per_shape: 10000
  grid_resolution: 64
  loop: {total_steps: 800, batch_shapes: 6, samples_per_shape: 700}
