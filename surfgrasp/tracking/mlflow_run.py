"""One MLflow run per stage execution, grouped under a parent run per pipeline invocation.

Uses ``MlflowClient`` with explicit run ids (no fluent global "active run"), so several
runs in one process (Hydra multirun, tests) never leak into each other.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import subprocess
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

GROUP_ENV = "SURFGRASP_RUN_GROUP"  # set it to group stages under a parent run yourself
# Set by `surfgrasp sweep` for the stages of one job: they nest under this existing run,
# which the job owns (stages never end it).
PARENT_ENV = "SURFGRASP_PARENT_RUN_ID"
_DVC_ENV = ("DVC_EXP_NAME", "DVC_EXP_BASELINE_REV", "DVC_ROOT", "DVC_STAGE")
_PARAM_BATCH = 100  # MLflow's limit of params per log_batch call
_PARAM_VALUE_MAX = 6000  # MLflow's limit on one param value
_METRIC_BATCH = 1000


def default_tracking_uri(root: Path, configured: str) -> str:
    """``MLFLOW_TRACKING_URI`` > configured > sqlite at the project root (absolute path)."""
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    if configured:
        return configured
    return f"sqlite:///{(root / 'mlflow.db').resolve()}"


def leaves(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """The leaves of nested mappings under dotted keys (``prefix`` before each)."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(leaves(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """MLflow params: dotted keys; lists and scalars become their JSON text."""
    return {name: (value if isinstance(value, str) else json.dumps(value))[:_PARAM_VALUE_MAX]
            for name, value in leaves(tree, prefix).items()}


def numeric_leaves(tree: Mapping[str, Any], prefix: str = "") -> dict[str, float]:
    """MLflow metrics: dotted keys, numbers only."""
    return {name: float(value) for name, value in leaves(tree, prefix).items()
            if isinstance(value, (int, float)) and not isinstance(value, bool)}


def params_hash(params: Mapping[str, Any]) -> str:
    """Short, stable hash of a stage's parameters."""
    blob = json.dumps(params, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def git_commit(root: Path) -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip() or None


def invocation_group() -> str | None:
    """Key shared by every stage of one pipeline invocation.

    ``SURFGRASP_RUN_GROUP`` wins; otherwise the nearest ``dvc`` ancestor process (every
    stage of one ``dvc repro`` / ``dvc exp run`` is its child) identifies the invocation.
    """
    env = os.environ.get(GROUP_ENV)
    if env:
        return env
    import psutil

    try:
        proc = psutil.Process().parent()
        while proc is not None:
            cmd = " ".join(proc.cmdline())
            if "dvc" in Path(proc.name()).name or "/dvc " in f"{cmd} " or " -m dvc" in cmd:
                return f"dvc-{proc.pid}-{int(proc.create_time())}"
            proc = proc.parent()
    except (psutil.Error, OSError):
        return None
    return None


class MlflowRun:
    """A stage's MLflow run; metrics are buffered and sent in batches."""

    def __init__(self, uri: str, experiment: str, stage: str, root: Path, artifact_root: Path):
        from mlflow.tracking import MlflowClient

        self.client = MlflowClient(tracking_uri=uri)
        self.experiment_id = ensure_experiment(self.client, experiment, artifact_root)
        self.stage = stage
        self.root = root
        self._metrics: list[Any] = []
        explicit = os.environ.get(PARENT_ENV) or None
        parent = explicit or self._parent_run_id()
        self._owns_parent = explicit is None
        tags = {"surfgrasp.stage": stage, "surfgrasp.role": "stage"}
        tags.update(self._common_tags())
        if parent:
            tags["mlflow.parentRunId"] = parent
        self.run_id = self.client.create_run(self.experiment_id, tags=tags, run_name=stage).info.run_id
        self.parent_run_id = parent
        log.info("MLflow run %s (stage %s) at %s", self.run_id, stage, uri)

    def _common_tags(self) -> dict[str, str]:
        tags = {f"dvc.{k[4:].lower()}": os.environ[k] for k in _DVC_ENV if os.environ.get(k)}
        commit = git_commit(self.root)
        if commit:
            tags["mlflow.source.git.commit"] = commit
        return tags

    def _parent_run_id(self) -> str | None:
        group = invocation_group()
        if group is None:
            return None
        found = self.client.search_runs(
            [self.experiment_id],
            filter_string=f"tags.`surfgrasp.group` = '{group}' and tags.`surfgrasp.role` = 'pipeline'",
            max_results=1,
        )
        if found:
            return found[0].info.run_id
        tags = {"surfgrasp.group": group, "surfgrasp.role": "pipeline", **self._common_tags()}
        name = "pipeline " + time.strftime("%Y-%m-%d %H:%M:%S")
        return self.client.create_run(self.experiment_id, tags=tags, run_name=name).info.run_id

    def log_params(self, params: Mapping[str, Any]) -> None:
        from mlflow.entities import Param

        flat = flatten(params)
        items = [Param(k, v) for k, v in sorted(flat.items())]
        for start in range(0, len(items), _PARAM_BATCH):
            self.client.log_batch(self.run_id, params=items[start : start + _PARAM_BATCH])
        self.client.set_tag(self.run_id, "surfgrasp.params_hash", params_hash(params))

    def log_metrics(self, metrics: Mapping[str, float], step: int = 0) -> None:
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        self._metrics.extend(Metric(k, float(v), now, step) for k, v in metrics.items())
        if len(self._metrics) >= _METRIC_BATCH:
            self.flush()

    def flush(self) -> None:
        while self._metrics:
            batch, self._metrics = self._metrics[:_METRIC_BATCH], self._metrics[_METRIC_BATCH:]
            self.client.log_batch(self.run_id, metrics=batch)

    def log_artifact(self, path: Path, artifact_path: str | None = None) -> None:
        self.client.log_artifact(self.run_id, str(path), artifact_path)

    def log_text(self, text: str, artifact_file: str) -> None:
        self.client.log_text(self.run_id, text, artifact_file)

    def end(self, status: str = "FINISHED") -> None:
        self.flush()
        self.client.set_terminated(self.run_id, status)
        if self.parent_run_id and self._owns_parent:
            self.client.set_terminated(self.parent_run_id, status)


def ensure_experiment(client: Any, name: str, artifact_root: Path) -> str:
    """Get or create the experiment; tolerate another process creating it first.

    A local store keeps artifacts in ``artifact_root``; a tracking server chooses its own
    artifact location (proxied artifacts), which every client can reach through it.
    """
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    remote = str(client.tracking_uri).startswith(("http://", "https://", "databricks"))
    location = None if remote else artifact_root.resolve().as_uri()
    try:
        return client.create_experiment(name, artifact_location=location)
    except Exception:  # a concurrent creator won the race; its experiment is the one to use
        found = client.get_experiment_by_name(name)
        if found is None:
            raise
        return found.experiment_id


class NullRun:
    """Stands in for MlflowRun when tracking is off."""

    run_id = None
    parent_run_id = None

    def log_params(self, params: Mapping[str, Any]) -> None: ...
    def log_metrics(self, metrics: Mapping[str, float], step: int = 0) -> None: ...
    def flush(self) -> None: ...
    def log_artifact(self, path: Path, artifact_path: str | None = None) -> None: ...
    def log_text(self, text: str, artifact_file: str) -> None: ...
    def end(self, status: str = "FINISHED") -> None: ...
