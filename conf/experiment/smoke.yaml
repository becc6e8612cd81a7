# @package _global_
# Seconds per stage: the test suite's end-to-end run.
data:
  prepare:
    counts:
      mug: {train: 3, test: 2}
      bowl: {train: 0, test: 1}
      bottle: {train: 0, test: 1}
      can: {train: 0, test: 1}
      box: {train: 0, test: 1}
      bag: {train: 0, test: 1}
      headphones: {train: 0, test: 1}
      prim_cylinder: {train: 2, test: 0}
      prim_cuboid: {train: 2, test: 0}
    trace_objects: 1
  sdf:
    num_samples: 8000
    num_surface_points: 2000
    trace_objects: 1
