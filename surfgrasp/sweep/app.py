"""`surfgrasp sweep`: a Hydra application over conf/ (primary config conf/sweep.yaml).

    surfgrasp sweep -m transfer.fit.steps=50,100 transfer.candidates.count=8,12
    surfgrasp sweep -m hydra/launcher=joblib hydra.launcher.n_jobs=2 experiment=smoke train.seed=0,1
    surfgrasp sweep -m hydra/launcher=submitit_slurm ...   # docs/cluster.md

Every combination is one job (sweep/job.py); Hydra's sweeper and launcher plugins decide
how jobs are enumerated and where they run. Runs from the project root (it changes there).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from surfgrasp.artifacts import find_root


def task(cfg: DictConfig) -> dict[str, Any]:
    """Hydra task function: one job of the sweep (or the single run without ``-m``)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from surfgrasp.sweep.job import run_job

    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    root = Path(hc.runtime.cwd)
    sweep_dir = Path(hc.sweep.dir) if multirun else None
    if sweep_dir is not None and not sweep_dir.is_absolute():
        sweep_dir = root / sweep_dir
    num = int(hc.job.num) if multirun and hc.job.num is not None else 0
    outcome = run_job(cfg, root, Path(hc.runtime.output_dir), num, list(hc.overrides.task), sweep_dir)
    return outcome.to_json()


def main(argv: Sequence[str]) -> int:
    """Hand ``argv`` to Hydra (``-m``, overrides, ``--cfg job``, ``--help`` ...)."""
    import hydra

    from surfgrasp.hygiene import StageTerminated, terminate_as_exception
    from surfgrasp.sweep import callbacks

    root = find_root()
    os.chdir(root)
    saved = sys.argv
    sys.argv = ["surfgrasp sweep", *argv]
    try:
        with terminate_as_exception():  # SIGTERM unwinds, so jobs and the parent run get ended
            hydra.main(version_base="1.3", config_path=str(root / "conf"), config_name="sweep")(task)()
    except (KeyboardInterrupt, StageTerminated):
        callbacks.exit_status = "KILLED"  # the exit hook ends the sweep's parent run so
        raise
    finally:
        sys.argv = saved
    return 0
