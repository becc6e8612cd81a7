# Local-surface model size (surfgrasp/models/local_surface.py documents each field).
# The demo size; experiment=paper sets the release's 256-wide, full Hyper-Net.
code_dim: 64
hidden: 128
n_layers: 5
encoding:
  n_freqs: 5
  window_start: 0.1
  window_end: 0.5
hyper:
  mode: film
  hidden: 256
  hidden_layers: 1
  rank: 4
