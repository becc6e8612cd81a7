# Composed into params.yaml (`surfgrasp-config`; DVC does the same on `dvc exp run -S`).
# Group defaults hold the method's settings; experiment/ holds run sizes (demo, smoke, paper).
defaults:
  - data: default
  - model: default
  - train: default
  - sim: default
  - sim@evaluate.lenient: lenient  # stage evaluate's lenient column
  - transfer: default
  - align: default
  - evaluate: default
  - tune: default
  - auto: default
  - ablation: default
  - report: default
  - ndf: default
  - tracking: default
  - inputs: default
  - _self_
  - experiment: demo

seed: 0
device: cpu
# Resolving this checks the whole composed config against the schema and its ranges, so a
# bad override fails while composing, also in `dvc exp run -S` before DVC writes params.yaml
# or deletes any output (surfgrasp/config/compose.py, docs/faults.md).
validated: ${surfgrasp.validate:}
