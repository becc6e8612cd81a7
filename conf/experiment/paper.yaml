# @package _global_
# The paper's counts (docs/method.md: training, evaluation); sized for a GPU machine.
data:
  prepare:
    counts:
      mug: {train: 64, val: 6, test: 16}  # 64 training shapes; Table 2/3: 16 test mugs
      bowl: {train: 0, val: 6, test: 65}
      bottle: {train: 0, val: 6, test: 35}
      can: {train: 0, val: 6, test: 16}
      box: {train: 0, val: 6, test: 16}
      bag: {train: 0, val: 6, test: 23}
      headphones: {train: 0, val: 6, test: 22}
      prim_cylinder: {train: 32, val: 0, test: 0}
      prim_cuboid: {train: 32, val: 0, test: 0}
      cup: {train: 8, val: 6, test: 12}  # not in the paper: about half and twice a mug's size
      pitcher: {train: 8, val: 6, test: 12}
  sdf:
    num_samples: 500000  # DeepSDF: 500k per mesh
# The release's network: 256 wide, 128-d codes, every SDF-Net weight from the Hyper-Net.
model:
  code_dim: 128
  hidden: 256
  hyper:
    mode: full
    hidden: 256
train:
  surfaces:
    handle:
      loop: {total_steps: 8000, batch_shapes: 16, samples_per_shape: 2000}
    rim:
      loop: {total_steps: 8000, batch_shapes: 16, samples_per_shape: 2000}
    cylinder:
      loop: {total_steps: 8000, batch_shapes: 16, samples_per_shape: 2000}
align:  # Table 1: 64 shapes per category (fewer where a family has fewer), 5 repetitions
  shapes_per_category: 64
  repeats: 5
  max_samples_per_shape: 100000
  torch_threads: 0
  processes: 1  # one training after the other, each on every core (or the GPU)
  loop: {total_steps: 8000, batch_shapes: 16, samples_per_shape: 2000}
report:
  experiment_note: "experiment paper (the paper's object counts and the release's network and steps)"
ndf:  # NDF at its release's sizes, for a GPU
  model: {latent_channels: 256, encoder_hidden: 128, encoder_layers: 4, decoder_hidden: 128, decoder_layers: 5}
  train:
    extra_shapes: 200
    val_shapes: 16
    samples_per_shape: 100000
    steps: 50000
    batch_shapes: 16
    cloud_points: 1024
    query_points: 2048
    lr: 0.0001
    occupancy_margin_m: 0.0
    checkpoint_every: 2000
    log_every: 100
    val_every: 2000
    val_rotations: 4
  transfer:
    query_points: 500
    steps: 500
    starts: 10
auto:  # --surface auto scored on every test object (the demo: the first 8 of each family)
  test_objects: 0
