# @package hydra.launcher
# `surfgrasp sweep -m hydra/launcher=slurm tracking=server sweep.cache_dir=/shared/... ...`:
# one SLURM job per combination through Hydra's submitit plugin (docs/cluster.md).
# Every field of the plugin's submitit_slurm can be overridden: hydra.launcher.partition=gpu
defaults:
  - submitit_slurm
  - _self_

timeout_min: 120        # the demo pipeline takes ~30 min on 2 cores; a job reruns only what changed
cpus_per_task: 2        # the pipeline is sized for 2 cores (evaluate.processes)
mem_gb: 24
nodes: 1
tasks_per_node: 1
partition: ${oc.env:SURFGRASP_SLURM_PARTITION,null}
account: ${oc.env:SURFGRASP_SLURM_ACCOUNT,null}
array_parallelism: 16   # jobs of one sweep running at once
