# `surfgrasp sweep [-m] overrides...`: Hydra (multi)run over the whole pipeline (docs/sweeps.md).
# The pipeline config is config.yaml's composition, exactly what params.yaml holds; the
# `sweep` node and Hydra's own settings below never reach a job's params.yaml.
defaults:
  - config
  - _self_

sweep:
  name: ""             # MLflow name of the sweep's parent run; "" = "sweep <sweep id>"
  targets: []          # `dvc repro` targets of each job; [] = the whole pipeline (ends with report)
  cache_dir: ""        # DVC cache shared by every job; "" = the project's (.dvc/cache)
  cache_type: [reflink, hardlink, copy]  # DVC cache.type: links are cheap, copies always work
  keep_workspace: true # keep each job's project copy; its outputs stay in the cache either way

hydra:
  help:
    app_name: surfgrasp sweep
    header: "${hydra.help.app_name}: the pipeline once per combination of overrides (docs/sweeps.md)"
  job:
    name: sweep
    chdir: false       # jobs resolve the project root from here; each writes only its own dir
  run:
    dir: artifacts/sweeps/run_${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: artifacts/sweeps/${now:%Y-%m-%d_%H-%M-%S}
    subdir: job_${hydra.job.num}
  callbacks:
    sweep:
      _target_: surfgrasp.sweep.callbacks.SweepCallback
