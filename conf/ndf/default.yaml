# Neural Descriptor Fields, the paper's baseline (surfgrasp/ndf/config.py documents every field;
# docs/ndf.md the method). Run sizes are in conf/experiment/.
model:
  latent_channels: 32
  encoder_hidden: 32
  encoder_layers: 3
  encoder_knn: 16
  decoder_hidden: 64
  decoder_layers: 4
  units_per_m: 10.0
  negative_slope: 0.2
  cloud_sampling: fps  # fps: farthest-point input subsamples, chosen on val (docs/ndf.md); random: NDF's
train:
  seed: ${seed}
  families: [mug]
  extra_shapes: 0
  val_shapes: 4
  samples_per_shape: 20000
  steps: 1000
  batch_shapes: 8
  cloud_points: 512
  fps_pool: 16  # model.cloud_sampling fps: subsamples made per shape, one drawn every step
  query_points: 1024
  lr: 0.001
  occupancy_margin_m: 0.0
  scale_jitter: 0.1
  checkpoint_every: 200
  log_every: 50
  val_every: 250
  val_rotations: 2
  torch_threads: 0
transfer:
  seed: ${seed}
  rows: [mugs-handle, mugs-rim]
  scan_yaws: 0  # Table 3 (stage transfer): NDF on each object's first this many scanned yaws (0: all)
  query_points: 500
  query_half_extent_m: [0.02, 0.045, 0.03]
  query_center_m: [0.0, 0.0, -0.01]
  starts: 10
  steps: 300
  lr: 0.01
  init_translation_std_m: 0.02
  demo_points: 2000
  cad_points: 2000
  encode_points: ${ndf.train.cloud_points}  # the density the encoder was trained on
  encode_repeats: 8
