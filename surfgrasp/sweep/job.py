"""One sweep job: the pipeline for one combination of overrides, logged as one MLflow run.

The job composes its params.yaml from the Hydra config it was given, builds a DVC project
of its own that shares the project's cache (sweep/workspace.py), and runs `dvc repro` in it.
Stages whose inputs and params match an earlier run anywhere (another job, another sweep,
the project's own `dvc repro`) are checked out of DVC's run cache instead of being run.

MLflow: the job's run (params = its overrides) nests under the sweep's parent run; each
stage that actually runs nests under the job's run; and every stage's metrics file, run or
cached, is logged on the job's run as ``<stage>.<metric>``.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from surfgrasp import io
from surfgrasp.config.compose import to_yaml, validate
from surfgrasp.config.schema import Config
from surfgrasp.hygiene import end_status
from surfgrasp.sweep.config import SweepSettings, sweep_settings
from surfgrasp.sweep.workspace import dvc_cache_dir, make_job_project
from surfgrasp.tracking.mlflow_run import (
    GROUP_ENV,
    PARENT_ENV,
    default_tracking_uri,
    ensure_experiment,
    git_commit,
    numeric_leaves,
    open_client,
    owner_tags,
)

log = logging.getLogger(__name__)

SWEEP_FILE = "sweep.json"  # in the sweep directory, written before any job starts
JOB_FILE = "job.json"  # in each job's directory, written when it ends
_RAN = re.compile(r"Running stage '([^']+)'")
_CACHED = re.compile(r"Stage '([^']+)' is cached - skipping run")
_UNCHANGED = re.compile(r"Stage '([^']+)' didn't change, skipping")


class SweepJobError(RuntimeError):
    """`dvc repro` failed in a job: the message names the job, its log and the last lines."""


@dataclass
class JobOutcome:
    num: int
    overrides: list[str]
    project: Path
    run_id: str | None
    ran: list[str] = field(default_factory=list)  # stages executed by this job
    cached: list[str] = field(default_factory=list)  # stages restored from the run cache
    metrics: dict[str, float] = field(default_factory=dict)
    wall_s: float = 0.0
    status: str = "FINISHED"

    def to_json(self) -> dict[str, Any]:
        return {
            "num": self.num,
            "overrides": self.overrides,
            "project": str(self.project),
            "run_id": self.run_id,
            "stages_run": self.ran,
            "stages_cached": self.cached,
            "wall_s": round(self.wall_s, 3),
            "status": self.status,
            "metrics": self.metrics,
        }


def split_config(cfg: DictConfig, source: str) -> tuple[Config, str, SweepSettings]:
    """(pipeline config, its params.yaml text, sweep settings) of a composed sweep config."""
    node = cfg.get("sweep")
    pipe = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "sweep"])
    OmegaConf.resolve(pipe)
    return validate(pipe, source), to_yaml(pipe), sweep_settings(node, source)


def override_params(overrides: Sequence[str]) -> dict[str, str]:
    """``key=value`` override strings as MLflow params (``+``/``++``/``~`` prefixes dropped)."""
    out: dict[str, str] = {}
    for item in overrides:
        key, sep, value = item.partition("=")
        out[key.lstrip("+~")] = value if sep else "<deleted>"
    return out


def collect_metrics(project: Path) -> dict[str, float]:
    """Every numeric leaf of the workspace's metrics/*.json as ``<file stem>.<key>``."""
    out: dict[str, float] = {}
    for path in sorted((project / "metrics").glob("*.json")):
        out.update(numeric_leaves(io.read_json(path), f"{path.stem}."))
    return out


def stage_events(lines: Sequence[str]) -> tuple[list[str], list[str]]:
    """(stages run, stages taken from the run cache or unchanged) from `dvc repro` output."""
    ran, cached = [], []
    for line in lines:
        if m := _RAN.search(line):
            ran.append(m.group(1))
        elif m := (_CACHED.search(line) or _UNCHANGED.search(line)):
            cached.append(m.group(1))
    return ran, cached


def read_sweep_file(sweep_dir: Path) -> dict[str, Any] | None:
    path = sweep_dir / SWEEP_FILE
    return io.read_json(path) if path.is_file() else None


class _JobRun:
    """The job's MLflow run (or nothing when tracking is off)."""

    def __init__(
        self, cfg: Config, root: Path, sweep: Mapping[str, Any] | None, num: int, overrides: list[str]
    ):
        self.client = None
        self.run_id: str | None = None
        if not cfg.tracking.mlflow:
            return
        from mlflow.entities import Param

        self.uri = (sweep or {}).get("tracking_uri") or default_tracking_uri(root, cfg.tracking.tracking_uri)
        self.client = open_client(self.uri)
        experiment_id = ensure_experiment(self.client, cfg.tracking.experiment, root / "mlartifacts")
        tags = {
            "surfgrasp.role": "job",
            "surfgrasp.job": str(num),
            "surfgrasp.overrides": " ".join(overrides),
            **owner_tags(),
        }
        if os.environ.get("DVC_EXP_NAME"):
            tags["dvc.exp_name"] = os.environ["DVC_EXP_NAME"]
        if sweep:
            tags["surfgrasp.sweep"] = sweep["sweep_id"]
            tags["mlflow.parentRunId"] = sweep["parent_run_id"]
        commit = git_commit(root)
        if commit:
            tags["mlflow.source.git.commit"] = commit
        name = f"job {num}: {' '.join(overrides) or '(defaults)'}"[:250]
        self.run_id = self.client.create_run(experiment_id, tags=tags, run_name=name).info.run_id
        params = [Param(k, v[:6000]) for k, v in sorted(override_params(overrides).items())]
        if params:
            self.client.log_batch(self.run_id, params=params)

    def log_text(self, text: str, name: str) -> None:
        if self.client:
            self.client.log_text(self.run_id, text, name)

    def end(self, outcome: JobOutcome) -> None:
        if not self.client:
            return
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        metrics = {
            **outcome.metrics,
            "sweep.stages_run": len(outcome.ran),
            "sweep.stages_cached": len(outcome.cached),
            "sweep.wall_s": outcome.wall_s,
        }
        items = [Metric(k, float(v), now, 0) for k, v in sorted(metrics.items())]
        for start in range(0, len(items), 1000):
            self.client.log_batch(self.run_id, metrics=items[start : start + 1000])
        self.client.set_tag(self.run_id, "surfgrasp.stages_run", ",".join(outcome.ran))
        self.client.set_tag(self.run_id, "surfgrasp.stages_cached", ",".join(outcome.cached))
        self.client.set_terminated(self.run_id, outcome.status)


def _dvc_env(run: _JobRun, project: Path, group: str) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("DVC_ROOT", None)  # the stages' root is the job's workspace
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(project), env.get("PYTHONPATH", "")) if p)
    env["DVC_NO_ANALYTICS"] = "1"
    env[GROUP_ENV] = group
    if run.run_id:
        env["MLFLOW_TRACKING_URI"] = run.uri
        env[PARENT_ENV] = run.run_id
    return env


def run_dvc_repro(
    project: Path, targets: Sequence[str], env: Mapping[str, str], log_file: Path, prefix: str
) -> tuple[int, list[str]]:
    """`dvc repro` in ``project``: output streamed to the logger and ``log_file``."""
    cmd = [sys.executable, "-m", "dvc", "repro", *targets]
    lines: list[str] = []
    with open(log_file, "w", encoding="utf-8") as sink:
        sink.write("$ " + " ".join(cmd) + "\n")
        proc = subprocess.Popen(
            cmd,
            cwd=project,
            env=dict(env),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        )
        assert proc.stdout is not None
        for line in proc.stdout:
            sink.write(line)
            sink.flush()
            line = line.rstrip()
            lines.append(line)
            if _RAN.search(line) or _CACHED.search(line) or _UNCHANGED.search(line):
                log.info("%s %s", prefix, line)
        rc = proc.wait()
    return rc, lines


def run_job(
    cfg: DictConfig, root: Path, job_dir: Path, num: int, overrides: list[str], sweep_dir: Path | None
) -> JobOutcome:
    """Run the pipeline for one composed config in ``job_dir``/project; log it; return the outcome."""
    started = time.perf_counter()
    pipeline_cfg, params_yaml, settings = split_config(cfg, f"sweep job {num} ({' '.join(overrides)})")
    sweep = read_sweep_file(sweep_dir) if sweep_dir else None
    project = make_job_project(
        root, job_dir / "project", params_yaml, dvc_cache_dir(root, settings.cache_dir), settings.cache_type
    )
    run = _JobRun(pipeline_cfg, root, sweep, num, overrides)
    prefix = f"[job {num}]"
    log.info("%s %s -> %s", prefix, " ".join(overrides) or "(defaults)", project)
    group = f"sweep-{(sweep or {}).get('sweep_id', 'none')}-job-{num}-{os.getpid()}"
    outcome = JobOutcome(num, list(overrides), project, run.run_id)
    try:
        run.log_text(params_yaml, "config/params.yaml")
        rc, lines = run_dvc_repro(
            project, settings.targets, _dvc_env(run, project, group), job_dir / "dvc_repro.log", prefix
        )
        outcome.ran, outcome.cached = stage_events(lines)
        if rc != 0:
            tail = "\n".join(lines[-15:])
            raise SweepJobError(
                f"{prefix} `dvc repro` failed (exit {rc}); log {job_dir / 'dvc_repro.log'}:\n{tail}"
            )
        outcome.metrics = collect_metrics(project)
        if (project / "dvc.lock").is_file():
            shutil.copy2(project / "dvc.lock", job_dir / "dvc.lock")
    except BaseException as exc:  # the sweep's parent is failed by SweepCallback.on_job_end
        outcome.status = end_status(exc)
        raise
    finally:
        outcome.wall_s = time.perf_counter() - started
        run.end(outcome)
        io.write_json(job_dir / JOB_FILE, outcome.to_json())
    log.info(
        "%s done in %.1f s: %d stage(s) run (%s), %d from cache",
        prefix,
        outcome.wall_s,
        len(outcome.ran),
        ", ".join(outcome.ran) or "none",
        len(outcome.cached),
    )
    if not settings.keep_workspace:
        shutil.rmtree(project)
    return outcome
