# Training loop of one surface model (surfgrasp/training/config.py documents each field).
# Weights and learning rates: the paper's w1..w3 and the release's learning rates.
total_steps: 2000
max_steps: 0
batch_shapes: 8
samples_per_shape: 1000
frac_surface: 0.5
frac_positive: 0.25
sphere_radius: 0.5
reselect_every: 0
loss:  # shared with transfer.fit.loss (surfgrasp/training/config.py LossWeights)
  clamp_delta: 0.5
  sdf_scale_correction: true
  w_sdf: 3000.0
  w_code: 10000.0
  w_trans: 100.0
  trans_margin: 0.5
lr_net: 0.0001
lr_codes: 0.0001
lr_pose: 0.001
code_std: 0.01
fix_pose: false
fix_scale: false
anchor: 0
checkpoint_every: 0
keep_checkpoints: 2
snapshot_every: 0
progress_bar: true
