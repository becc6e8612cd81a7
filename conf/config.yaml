# Composed into params.yaml (`surfgrasp-config`; DVC does the same on `dvc exp run -S`).
# Group defaults hold the method's settings; experiment/ holds run sizes (demo, smoke, paper).
defaults:
  - data: default
  - model: default
  - train: default
  - sim: default
  - transfer: default
  - align: default
  - evaluate: default
  - report: default
  - ndf: default
  - tracking: default
  - inputs: default
  - _self_
  - experiment: demo

seed: 0
device: cpu
