# @package _global_
# Seconds per stage: the test suite's end-to-end run.
data:
  prepare:
    counts:
      mug: {train: 3, val: 1, test: 2}
      bowl: {train: 0, val: 1, test: 1}
      bottle: {train: 0, val: 1, test: 1}
      can: {train: 0, val: 1, test: 1}
      box: {train: 0, val: 1, test: 1}
      bag: {train: 0, val: 1, test: 1}
      headphones: {train: 0, val: 1, test: 1}
      prim_cylinder: {train: 2, val: 0, test: 0}
      prim_cuboid: {train: 2, val: 0, test: 0}
      cup: {train: 0, val: 1, test: 1}  # a val object: a family with test objects needs its NOCS representative
      pitcher: {train: 0, val: 1, test: 1}
    trace_objects: 1
    external:  # two of the real development set (conf/data/default.yaml): every real-* row has one
      - {path: "pybullet_data:objects/mug.obj", family: mug, group: real, name: real_pybullet_mug,
         target_height_m: 0.1, yaw_deg: -90.0, grasps: data/real/real_pybullet_mug.yaml}
      - {path: "robosuite:models/assets/objects/meshes/can.stl", family: can, group: real,
         name: real_robosuite_can, grasps: data/real/real_robosuite_can.yaml}
  sdf:
    num_samples: 8000
    num_surface_points: 2000
    trace_objects: 1
model:
  code_dim: 16
  hidden: 32
  hyper:
    hidden: 32
train:
  snapshots: 2
  log_every: 5
  surfaces:
    handle:
      anchor: mug_train_000  # 3 train mugs here
      max_samples_per_shape: 3000
      loop: {total_steps: 20, batch_shapes: 3, samples_per_shape: 200, checkpoint_every: 10, progress_bar: false}
    rim:
      max_samples_per_shape: 3000
      loop: {total_steps: 20, batch_shapes: 3, samples_per_shape: 200, checkpoint_every: 10, progress_bar: false}
    cylinder:
      max_samples_per_shape: 3000
      loop: {total_steps: 20, batch_shapes: 3, samples_per_shape: 200, checkpoint_every: 10, progress_bar: false}
align:  # families with 2+ objects in the smoke data
  categories: [mug, prim_cuboid]
  shapes_per_category: 2
  repeats: 2
  max_samples_per_shape: 2000
  grid_resolution: 16
  chamfer_points: 500
  saved_meshes: 1
  snapshots: 2
  log_every: 5
  processes: 1  # tiny trainings: worker start-up would cost more than it saves
  loop: {total_steps: 20, batch_shapes: 2, samples_per_shape: 200, progress_bar: false}
tune:  # a handful of trials: worker start-up would cost more than it saves
  processes: 1
evaluate:
  record_every_steps: 60
  trace_points: 100
report:
  experiment_note: "experiment smoke (a handful of objects, a few steps: checks the plumbing, not the method)"
sim:
  # 80x60 views sample a surface every ~7 mm: the default DBSCAN radius (12 mm) splits the
  # objects into fragments, so cluster wider and accept smaller objects
  scan: {num_views: 3, width_px: 80, height_px: 60,
         segment: {cluster_eps_m: 0.02, cluster_min_points: 4, min_object_points: 20}}
transfer:
  processes: 1
  candidates: {count: 4, yaw_step_deg: 90.0}
  fit: {steps: 10, prune_after: 3, prune_keep: 2}
  nocs: {yaw_errors_deg: [0.0, 40.0]}
  precision: {yaws_deg: [0.0, 20.0], timing_counts: [4], timing_objects: 1, candidates: {n_per_base: 4}}
ndf:
  model: {latent_channels: 8, encoder_hidden: 8, encoder_layers: 1, decoder_hidden: 16, decoder_layers: 2,
          encoder_knn: 8}
  train: {extra_shapes: 1, val_shapes: 1, samples_per_shape: 2000, steps: 6, batch_shapes: 2, cloud_points: 64,
          query_points: 128, checkpoint_every: 3, log_every: 2, val_every: 3, val_rotations: 1}
  transfer: {query_points: 50, starts: 2, steps: 3, demo_points: 300, cad_points: 300, encode_repeats: 2}
auto:  # a handful of fits: worker start-up would cost more than it saves
  processes: 1
