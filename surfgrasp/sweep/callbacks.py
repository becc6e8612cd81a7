"""Hydra callback around a multirun: the sweep's parent MLflow run, made before any job.

``on_multirun_start`` runs once in the launching process, before the launcher (basic,
joblib, submitit) starts jobs: it creates the tracking database and the experiment (so
concurrent jobs never race on creating them) and the sweep's parent run, and writes
<sweep dir>/sweep.json, which every job reads to nest its run under the parent.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from surfgrasp import io
from surfgrasp.sweep.config import sweep_settings
from surfgrasp.sweep.job import JOB_FILE, SWEEP_FILE, read_sweep_file
from surfgrasp.tracking.mlflow_run import default_tracking_uri, ensure_experiment, git_commit

log = logging.getLogger(__name__)


def _sweep_dir(config: DictConfig) -> Path:
    path = Path(config.hydra.sweep.dir)
    return path if path.is_absolute() else Path(config.hydra.runtime.cwd) / path


class SweepCallback(Callback):
    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        root = Path(config.hydra.runtime.cwd)
        sweep_dir = _sweep_dir(config)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        settings = sweep_settings(config.get("sweep"), "conf/sweep.yaml")
        sweep_id = sweep_dir.name
        overrides = list(config.hydra.overrides.task)
        record: dict[str, Any] = {"sweep_id": sweep_id, "sweep_dir": str(sweep_dir), "overrides": overrides,
                                  "started": time.strftime("%Y-%m-%dT%H:%M:%S"), "parent_run_id": None,
                                  "tracking_uri": None}
        if config.tracking.mlflow:
            from mlflow.tracking import MlflowClient

            uri = default_tracking_uri(root, config.tracking.tracking_uri)
            client = MlflowClient(tracking_uri=uri)
            experiment_id = ensure_experiment(client, config.tracking.experiment, root / "mlartifacts")
            tags = {"surfgrasp.role": "sweep", "surfgrasp.sweep": sweep_id,
                    "surfgrasp.overrides": " ".join(overrides)}
            commit = git_commit(root)
            if commit:
                tags["mlflow.source.git.commit"] = commit
            name = settings.name or f"sweep {sweep_id}"
            run = client.create_run(experiment_id, tags=tags, run_name=name)
            client.log_text(run.info.run_id, "\n".join(overrides) + "\n", "sweep/overrides.txt")
            record.update(parent_run_id=run.info.run_id, tracking_uri=uri, experiment_id=experiment_id)
            log.info("sweep %s: MLflow parent run %s (%s)", sweep_id, run.info.run_id, uri)
        io.write_json(sweep_dir / SWEEP_FILE, record)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = _sweep_dir(config)
        record = read_sweep_file(sweep_dir) or {}
        jobs = [io.read_json(p) for p in sorted(sweep_dir.glob(f"*/{JOB_FILE}"))]
        failed = [j["num"] for j in jobs if j["status"] != "FINISHED"]
        summary = {**record, "jobs": len(jobs), "failed_jobs": failed,
                   "stages_run": sum(len(j["stages_run"]) for j in jobs),
                   "stages_cached": sum(len(j["stages_cached"]) for j in jobs)}
        io.write_json(sweep_dir / SWEEP_FILE, summary)
        if record.get("parent_run_id"):
            from mlflow.tracking import MlflowClient

            client = MlflowClient(tracking_uri=record["tracking_uri"])
            client.log_metric(record["parent_run_id"], "sweep.jobs", len(jobs))
            client.log_metric(record["parent_run_id"], "sweep.stages_run", summary["stages_run"])
            client.log_metric(record["parent_run_id"], "sweep.stages_cached", summary["stages_cached"])
            client.set_terminated(record["parent_run_id"], "FAILED" if failed else "FINISHED")
        log.info("sweep %s: %d job(s), %d stage run(s), %d from cache; compare: surfgrasp compare --sweep %s",
                 record.get("sweep_id"), len(jobs), summary["stages_run"], summary["stages_cached"],
                 record.get("sweep_id"))
