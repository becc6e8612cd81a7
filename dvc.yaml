# Stages read only their deps and params and write only their outs (see surfgrasp/artifacts.py).
# Deps list every package module a stage imports; tests/test_architecture.py checks them
# against the imports (and documents the few logging and config modules left out).
# `tracking` params never change an artifact and are deliberately not stage params.
stages:
  prepare:
    cmd: python stages/prepare.py
    deps:
      - stages/prepare.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - surfgrasp/objects
      - surfgrasp/transfer/pool.py
      - surfgrasp/pipeline/prepare.py
      - data/real  # the real development set's grasp annotations
      - requirements-assets.txt  # the versions of the packages its meshes come from
    params:
      - data.prepare
    outs:
      - data/meshes
      - artifacts/traces/prepare.rrd
    metrics:
      - metrics/prepare.json:
          cache: false

  sample:
    cmd: python stages/sample.py
    deps:
      - stages/sample.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - data/meshes
      - surfgrasp/sdf
      - surfgrasp/objects/io.py
      - surfgrasp/objects/spec.py
      - surfgrasp/pipeline/sample.py
    params:
      - data.sdf
    outs:
      - data/sdf
      - artifacts/traces/sample.rrd
    metrics:
      - metrics/sample.json:
          cache: false

  # One model per surface, trained at the same time (train.processes, one thread each).
  train:
    cmd: python stages/train.py
    deps:
      - stages/train.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - data/meshes
      - data/sdf
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/training
      - surfgrasp/pipeline/train.py
      - surfgrasp/pipeline/parallel.py
      - surfgrasp/transfer/candidates.py
      - surfgrasp/transfer/cloud.py
    params:
      - device
      - model
      - train.seed
      - train.surfaces
      - train.snapshots
      - train.log_every
      - train.torch_threads
    outs:
      - artifacts/models/handle
      - artifacts/models/rim
      - artifacts/models/cylinder
      - artifacts/traces/train_handle.rrd
      - artifacts/traces/train_rim.rrd
      - artifacts/traces/train_cylinder.rrd
    # artifacts/checkpoints/<surface> (resume after an interruption) is scratch, not an
    # output: a persistent output would keep the stage out of DVC's run cache, which
    # sweeps rely on to train the models once (docs/sweeps.md).
    metrics:
      - metrics/train_handle.json:
          cache: false
      - metrics/train_rim.json:
          cache: false
      - metrics/train_cylinder.json:
          cache: false

  # The NDF baseline (docs/ndf.md): occupancy network on the training mugs plus extra
  # procedural mugs generated and labelled inside the stage.
  train_ndf:
    cmd: python stages/train_ndf.py
    deps:
      - stages/train_ndf.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - data/meshes
      - data/sdf
      - surfgrasp/ndf
      - surfgrasp/objects
      - surfgrasp/sdf
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/training
      - surfgrasp/pipeline/train_ndf.py
    params:
      - device
      - ndf.model
      - ndf.train
      - data.sdf
      - data.prepare.families
    outs:
      - artifacts/models/ndf
      - artifacts/traces/train_ndf.rrd
      # artifacts/checkpoints/ndf is scratch (resume), as for stage train
    metrics:
      - metrics/train_ndf.json:
          cache: false

  # The model.hyper.mode ablation: the handle and rim models (ablation.surfaces) again with
  # ablation.hyper_mode, trained as stage train trains them.
  train_ablation:
    cmd: python stages/train_ablation.py
    deps:
      - stages/train_ablation.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - data/meshes
      - data/sdf
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/training
      - surfgrasp/pipeline/train.py
      - surfgrasp/pipeline/parallel.py
      - surfgrasp/transfer/candidates.py
      - surfgrasp/transfer/cloud.py
    params:
      - device
      - model
      - ablation
      - train.seed
      - train.surfaces.handle
      - train.surfaces.rim
      - train.snapshots
      - train.log_every
      - train.torch_threads
    outs:
      - artifacts/ablation_models/handle
      - artifacts/ablation_models/rim
      - artifacts/traces/train_ablation_handle.rrd
      - artifacts/traces/train_ablation_rim.rrd
    metrics:
      - metrics/train_ablation_handle.json:
          cache: false
      - metrics/train_ablation_rim.json:
          cache: false

  scan:
    cmd: python stages/scan.py
    deps:
      - stages/scan.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - data/meshes
      - surfgrasp/sim
      - surfgrasp/geometry/transforms.py
      - surfgrasp/objects
      - surfgrasp/perception/scene.py  # the scene segmentation of sim.scan.segmentation = scene
      - surfgrasp/transfer/cloud.py  # reached through scene.py
      - surfgrasp/pipeline/scan.py
    params:
      - sim
    outs:
      - artifacts/scans
      - artifacts/traces/scan.rrd
    metrics:
      - metrics/scan.json:
          cache: false

  # Every transfer setting is chosen here, on the val split (pipeline/tune.py).
  tune:
    cmd: python stages/tune.py
    deps:
      - stages/tune.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - artifacts/scans
      - artifacts/models/handle  # the surface models only: tune and auto never read the NDF
      - artifacts/models/rim
      - artifacts/models/cylinder
      - data/meshes
      - surfgrasp/transfer
      - surfgrasp/training/fitting.py
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/sim
      - surfgrasp/objects/io.py
      - surfgrasp/objects/spec.py
      - surfgrasp/eval/stats.py
      - surfgrasp/eval/attempts.py
      - surfgrasp/eval/parts.py
      - surfgrasp/pipeline/tune.py
    params:
      - tune
      - transfer
      - sim
    outs:
      - artifacts/tune  # choices.json (read by transfer), trials.json
      - artifacts/traces/tune.rrd
    metrics:
      - metrics/tune.json:
          cache: false

  # `--surface auto` (transfer/auto.py): every surface model on every val and (some) test
  # objects, each grasp checked and lifted; per-surface calibration and the rule chosen on val.
  auto:
    cmd: python stages/auto.py
    deps:
      - stages/auto.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - artifacts/scans
      - artifacts/models/handle  # the surface models only: tune and auto never read the NDF
      - artifacts/models/rim
      - artifacts/models/cylinder
      - artifacts/tune  # choices.json: each surface's fitting settings chosen on val
      - data/meshes
      - surfgrasp/transfer
      - surfgrasp/training/fitting.py
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/sim
      - surfgrasp/objects/io.py
      - surfgrasp/objects/spec.py
      - surfgrasp/eval/stats.py
      - surfgrasp/eval/attempts.py
      - surfgrasp/eval/parts.py
      - surfgrasp/pipeline/auto.py
    params:
      - auto
      - transfer
      - sim
    outs:
      - artifacts/auto  # calibration.json (read by --surface auto), fits.json
      - artifacts/traces/auto.rrd
    metrics:
      - metrics/auto.json:
          cache: false

  transfer:
    cmd: python stages/transfer.py
    deps:
      - stages/transfer.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - artifacts/scans
      - artifacts/models
      - artifacts/tune  # choices.json: the settings chosen on val
      - artifacts/ablation_models
      - data/meshes
      - surfgrasp/transfer
      - surfgrasp/training/fitting.py
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/pipeline/transfer.py
      - surfgrasp/ndf
    params:
      - transfer
      - sim.pregrasp_offset_m
      - sim.scan_yaws
      - ablation.hyper_mode
      - ablation.rows
      - ndf.transfer
    outs:
      - artifacts/transfer
      - artifacts/traces/transfer.rrd
    metrics:
      - metrics/transfer.json:
          cache: false

  precision:
    cmd: python stages/precision.py
    deps:
      - stages/precision.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - artifacts/scans
      - artifacts/models
      - artifacts/tune  # choices.json: mugs-handle's settings chosen on val
      - data/meshes
      - surfgrasp/transfer
      - surfgrasp/training/fitting.py
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/sim  # the lift trials
      - surfgrasp/eval/attempts.py  # and their part check
      - surfgrasp/eval/parts.py
      - surfgrasp/objects/io.py
      - surfgrasp/objects/spec.py
      - surfgrasp/eval/stats.py
      - surfgrasp/pipeline/precision.py
      - surfgrasp/report/paper.py
      - surfgrasp/ndf
    params:
      - transfer.seed
      - transfer.candidates
      - transfer.fit
      - transfer.max_fit_error
      - transfer.max_opening_m
      - transfer.opening
      - transfer.precision
      - transfer.rows
      - sim
      - evaluate.processes
      - ndf.transfer
    # Every output but metrics and plots is cached: DVC's run cache (which sweeps rely on)
    # skips stages with uncached ordinary outputs.
    outs:
      - artifacts/precision  # table2.md: Table 2 beside the paper's numbers
      - artifacts/traces/precision.rrd
    metrics:
      - metrics/precision.json:
          cache: false

  align:
    cmd: python stages/align.py
    deps:
      - stages/align.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - data/meshes
      - data/sdf
      - surfgrasp/eval
      - surfgrasp/geometry
      - surfgrasp/models
      - surfgrasp/training
      - surfgrasp/transfer/pool.py
      - surfgrasp/pipeline/align.py
    params:
      - device
      - model
      - align
    outs:
      - artifacts/align  # table1.md, results.json, meshes/
      - artifacts/traces/align.rrd
    metrics:
      - metrics/align.json:
          cache: false

  evaluate:
    cmd: python stages/evaluate.py
    deps:
      - stages/evaluate.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - artifacts/transfer
      - data/meshes
      - surfgrasp/sim
      - surfgrasp/geometry/transforms.py
      - surfgrasp/objects/io.py
      - surfgrasp/objects/spec.py
      - surfgrasp/eval/attempts.py
      - surfgrasp/eval/parts.py
      - surfgrasp/eval/stats.py
      - surfgrasp/pipeline/evaluate.py
    params:
      - sim
      - evaluate
    outs:
      - artifacts/evaluate
      - artifacts/traces/evaluate.rrd
    metrics:
      - metrics/evaluate.json:
          cache: false

  report:
    cmd: python stages/report.py
    deps:
      - stages/report.py
      - surfgrasp/artifacts.py
      - surfgrasp/io.py
      - metrics/align.json
      - metrics/prepare.json
      - metrics/tune.json
      - metrics/auto.json
      - metrics/precision.json
      - metrics/evaluate.json
      - metrics/train_handle.json
      - metrics/train_rim.json
      - metrics/train_cylinder.json
      - metrics/train_ndf.json
      - artifacts/transfer  # grasps.json and
      - artifacts/evaluate  # trials.json: where ours fails
      - surfgrasp/report
      - surfgrasp/pipeline/report.py
    params:
      - report
      - sim.lift_height_m
      - sim.hold_s
      - sim.success_lift_fraction
      - sim.success_contact_dist_m
      - data.prepare.seed
      - data.prepare.test_seed
      - sim.scan_seed
      - sim.scan_yaws
    outs:
      - artifacts/report/report.md  # cached (run cache); the plots and metrics are in git
      - artifacts/traces/report.rrd
    plots:
      - artifacts/report/success_vs_nocs_yaw.png:
          cache: false
      - artifacts/report/precision_vs_yaw.png:
          cache: false
      - artifacts/report/time_vs_candidates.png:
          cache: false
      - artifacts/report/auto_calibration.png:
          cache: false
      - artifacts/report/table3_success.png:
          cache: false
    metrics:
      - metrics/report.json:
          cache: false
