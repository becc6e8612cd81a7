"""Hydra callback around a multirun: the sweep's parent MLflow run, made before any job.

``on_multirun_start`` runs once in the launching process, before the launcher (basic,
joblib, submitit) starts jobs: it creates the tracking database and the experiment (so
concurrent jobs never race on creating them) and the sweep's parent run, and writes
<sweep dir>/sweep.json, which every job reads to nest its run under the parent.

The parent never stays RUNNING after the sweep: a failed job marks it FAILED where the job
runs (``on_job_end``, in the job's process for every launcher); Hydra skips
``on_multirun_end`` when a job failed, so an exit hook of the launching process ends a
parent still open as FAILED (KILLED after Ctrl-C or SIGTERM, see app.py); and a launcher
killed outright leaves owner tags for the stale-run sweep (tracking/mlflow_run.py).
"""

from __future__ import annotations

import atexit
import logging
import time
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from surfgrasp import io
from surfgrasp.sweep.config import sweep_settings
from surfgrasp.sweep.job import JOB_FILE, SWEEP_FILE, read_sweep_file
from surfgrasp.tracking.mlflow_run import (
    default_tracking_uri,
    end_stale_runs,
    ensure_experiment,
    git_commit,
    open_client,
    owner_tags,
)

log = logging.getLogger(__name__)

# The launching process's open parent run (uri, run id), and how an early exit ends it.
_open_parent: dict[str, str] = {}
exit_status = "FAILED"  # app.py sets KILLED when the sweep is interrupted


def _end_open_parent() -> None:
    """atexit: end the parent run as ``exit_status`` if the sweep did not end it."""
    if not _open_parent:
        return
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=_open_parent["uri"])
    try:
        if client.get_run(_open_parent["run_id"]).info.status == "RUNNING":
            client.set_terminated(_open_parent["run_id"], exit_status)
    except Exception as err:  # noqa: BLE001 - the exit must go on; the stale-run sweep is the fallback
        log.warning("could not end sweep run %s: %s", _open_parent["run_id"], err)
    _open_parent.clear()


atexit.register(_end_open_parent)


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
        record: dict[str, Any] = {
            "sweep_id": sweep_id,
            "sweep_dir": str(sweep_dir),
            "overrides": overrides,
            "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "parent_run_id": None,
            "tracking_uri": None,
        }
        if config.tracking.mlflow:
            uri = default_tracking_uri(root, config.tracking.tracking_uri)
            client = open_client(uri)
            experiment_id = ensure_experiment(client, config.tracking.experiment, root / "mlartifacts")
            end_stale_runs(client, experiment_id)
            tags = {
                "surfgrasp.role": "sweep",
                "surfgrasp.sweep": sweep_id,
                "surfgrasp.overrides": " ".join(overrides),
                **owner_tags(),
            }
            commit = git_commit(root)
            if commit:
                tags["mlflow.source.git.commit"] = commit
            name = settings.name or f"sweep {sweep_id}"
            run = client.create_run(experiment_id, tags=tags, run_name=name)
            client.log_text(run.info.run_id, "\n".join(overrides) + "\n", "sweep/overrides.txt")
            record.update(parent_run_id=run.info.run_id, tracking_uri=uri, experiment_id=experiment_id)
            _open_parent.update(uri=uri, run_id=run.info.run_id)
            log.info("sweep %s: MLflow parent run %s (%s)", sweep_id, run.info.run_id, uri)
        io.write_json(sweep_dir / SWEEP_FILE, record)

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        """A failed job fails the sweep: mark the parent now, from the job's own process."""
        if job_return.status != JobStatus.FAILED:
            return
        record = read_sweep_file(_sweep_dir(config)) or {}  # none outside a multirun
        if record.get("parent_run_id"):
            from mlflow.tracking import MlflowClient

            client = MlflowClient(tracking_uri=record["tracking_uri"])
            client.set_terminated(record["parent_run_id"], "FAILED")

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = _sweep_dir(config)
        record = read_sweep_file(sweep_dir) or {}
        jobs = [io.read_json(p) for p in sorted(sweep_dir.glob(f"*/{JOB_FILE}"))]
        failed = [j["num"] for j in jobs if j["status"] != "FINISHED"]
        summary = {
            **record,
            "jobs": len(jobs),
            "failed_jobs": failed,
            "stages_run": sum(len(j["stages_run"]) for j in jobs),
            "stages_cached": sum(len(j["stages_cached"]) for j in jobs),
        }
        io.write_json(sweep_dir / SWEEP_FILE, summary)
        if record.get("parent_run_id"):
            from mlflow.tracking import MlflowClient

            client = MlflowClient(tracking_uri=record["tracking_uri"])
            client.log_metric(record["parent_run_id"], "sweep.jobs", len(jobs))
            client.log_metric(record["parent_run_id"], "sweep.stages_run", summary["stages_run"])
            client.log_metric(record["parent_run_id"], "sweep.stages_cached", summary["stages_cached"])
            client.set_terminated(record["parent_run_id"], "FAILED" if failed else "FINISHED")
            _open_parent.clear()
        log.info(
            "sweep %s: %d job(s), %d stage run(s), %d from cache; compare: surfgrasp compare --sweep %s",
            record.get("sweep_id"),
            len(jobs),
            summary["stages_run"],
            summary["stages_cached"],
            record.get("sweep_id"),
        )
