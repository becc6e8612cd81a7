# Stage train: one local-surface model per surface type (docs/method.md#training).
defaults:
  - loop@surfaces.handle.loop: default
  - loop@surfaces.rim.loop: default
  - loop@surfaces.cylinder.loop: default
  - _self_

seed: ${seed}
snapshots: 5
log_every: 10
# The surfaces train at the same time, one process and one torch thread each: a small model's
# step gains 1.5x from a second thread (0.090 -> 0.061 s), three 1-thread trainings on 2
# cores finish in about 1.5x the time of one (surfgrasp/pipeline/parallel.py).
processes: 3
torch_threads: 1

surfaces:
  handle:
    # Mugs, cups and pitchers (about half and twice a mug's size), each placed by size. The
    # anchor is the first train mug with a D-shaped handle: with mug_train_000's square handle
    # as the anchor, the cups and pitchers drew every mug's alignment 1.6-1.9 cm off it, with
    # this one they do not (measured on the train split: docs/method.md#training).
    families: [mug, cup, pitcher]
    anchor: mug_train_007
    T_obj_grasp: null  # the anchor's expert handle grasp (data/meshes/<anchor>/meta.json)
    pre_aligned: false
    place_by_size: true
    size_quantile: ${transfer.candidates.size_quantile}
    sphere_radius_m: 0.035  # r = 0.5 units of a ~7 cm mug radius, as the release
    keep_radius_factor: 2.0
    max_samples_per_shape: 30000
    loop:
      checkpoint_every: 500
  rim:
    families: [mug, cup, pitcher]  # mugs, cups and pitchers (about half and twice a mug's size)
    anchor: mug_train_000
    T_obj_grasp: null
    pre_aligned: false
    place_by_size: true
    size_quantile: ${transfer.candidates.size_quantile}
    sphere_radius_m: 0.035
    keep_radius_factor: 2.0
    max_samples_per_shape: 30000
    loop:
      checkpoint_every: 500
  cylinder:
    families: [prim_cylinder, prim_cuboid]
    anchor: prim_cylinder_train_000
    T_obj_grasp: null
    # Primitives are expressed in their own side-grasp frames and their poses stay fixed.
    pre_aligned: true
    place_by_size: false  # pre-aligned: each object in its own grasp frame
    size_quantile: ${transfer.candidates.size_quantile}
    sphere_radius_m: 0.035
    keep_radius_factor: 2.0
    max_samples_per_shape: 30000
    loop:
      fix_pose: true
      checkpoint_every: 500
