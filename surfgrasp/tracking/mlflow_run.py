"""One MLflow run per stage execution, grouped under a parent run per pipeline invocation.

Uses ``MlflowClient`` with explicit run ids (no fluent global "active run"), so several
runs in one process (Hydra multirun, tests) never leak into each other.

Concurrency: processes that open a fresh sqlite store at once race on MLflow's schema
migration ("table experiments already exists"), and stages of one invocation that look
up their parent run at once would each create one. Both happen under ``store_lock``, a file
lock per store. Every run records its owner (host, pid, start time) as tags, so a run whose
process was killed without ending it is ended as KILLED at the next stage start
(``end_stale_runs``).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import subprocess
import tempfile
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from surfgrasp.owner import Owner, start_time

log = logging.getLogger(__name__)

GROUP_ENV = "SURFGRASP_RUN_GROUP"  # set it to group stages under a parent run yourself
# Set by `surfgrasp sweep` for the stages of one job: they nest under this existing run,
# which the job owns (stages never end it).
PARENT_ENV = "SURFGRASP_PARENT_RUN_ID"
_DVC_ENV = ("DVC_EXP_NAME", "DVC_EXP_BASELINE_REV", "DVC_ROOT", "DVC_STAGE")
_PARAM_BATCH = 100  # MLflow's limit of params per log_batch call
_PARAM_VALUE_MAX = 6000  # MLflow's limit on one param value
_METRIC_BATCH = 1000
_LOCK_TIMEOUT_S = 300  # a store migration takes seconds; minutes means a hung process
OWNER_TAGS = ("surfgrasp.host", "surfgrasp.pid", "surfgrasp.pid_start")


class TrackingLockTimeout(RuntimeError):
    """Another process held the tracking store's lock for longer than _LOCK_TIMEOUT_S."""


def _lock_file(uri: str) -> Path:
    """A sqlite store's lock lies beside the database; any other store's in the temp folder."""
    parsed = urlparse(uri)
    if parsed.scheme == "sqlite" and parsed.path not in ("", "/", "/:memory:"):
        db = Path(parsed.path[1:])  # sqlite:////abs/x.db -> /abs/x.db; sqlite:///x.db -> x.db
        return db.with_name(db.name + ".lock")
    digest = hashlib.sha256(uri.encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"surfgrasp-mlflow-{os.getuid()}-{digest}.lock"


@contextlib.contextmanager
def store_lock(uri: str) -> Iterator[None]:
    """Serialise store creation and parent-run lookup among this host's processes."""
    from filelock import FileLock, Timeout

    path = _lock_file(uri)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with FileLock(str(path), timeout=_LOCK_TIMEOUT_S):
            yield
    except Timeout as err:
        raise TrackingLockTimeout(
            f"{path}: waited {_LOCK_TIMEOUT_S} s for the MLflow store lock; is a stage hanging?"
        ) from err


# A tracking server that does not answer: MLflow's defaults retry 7 times with a backoff
# factor of 2 and wait 120 s a request (over 4 minutes before an error). Ours: a few seconds,
# then one line. A value the user set in the environment wins.
HTTP_DEFAULTS = {
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "1",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "5",
}


def bounded_http() -> None:
    """Set MLflow's HTTP retry and timeout defaults (HTTP_DEFAULTS) where the environment does not."""
    for key, value in HTTP_DEFAULTS.items():
        os.environ.setdefault(key, value)


def open_client(uri: str) -> Any:
    """An MlflowClient for ``uri``, made under the store lock: making one opens the store, which
    creates and migrates a fresh sqlite database. HTTP requests are bounded (bounded_http)."""
    from mlflow.tracking import MlflowClient

    bounded_http()
    with store_lock(uri):
        return MlflowClient(tracking_uri=uri)


def owner_tags() -> dict[str, str]:
    owner = Owner.current()
    return {
        "surfgrasp.host": owner.host,
        "surfgrasp.pid": str(owner.pid),
        "surfgrasp.pid_start": str(owner.start),
    }


def run_owner(tags: Mapping[str, str]) -> Owner | None:
    try:
        return Owner(tags["surfgrasp.host"], int(tags["surfgrasp.pid"]), int(tags["surfgrasp.pid_start"]))
    except (KeyError, ValueError):
        return None


def end_stale_runs(client: Any, experiment_id: str) -> list[str]:
    """End as KILLED this host's RUNNING runs whose owner process is dead; return their ids."""
    from mlflow.exceptions import MlflowException

    host = Owner.current().host
    try:
        found = client.search_runs(
            [experiment_id],
            max_results=1000,
            filter_string=(f"attributes.status = 'RUNNING' and tags.`surfgrasp.host` = '{host}'"),
        )
    except MlflowException as err:  # clean-up must never stop a stage
        log.warning("could not look for stale MLflow runs: %s", err)
        return []
    ended = []
    for run in found:
        owner = run_owner(run.data.tags)
        if owner is not None and owner.alive() is False:
            client.set_tag(
                run.info.run_id, "surfgrasp.ended_by", f"stale-run sweep of {Owner.current().token}"
            )
            client.set_terminated(run.info.run_id, "KILLED")
            ended.append(run.info.run_id)
            log.warning(
                "MLflow run %s (%s) was left RUNNING by dead process %s: ended as KILLED",
                run.info.run_id,
                run.info.run_name,
                owner.token,
            )
    return ended


class TrackingUriError(ValueError):
    """A tracking URI carries credentials (they would reach params.yaml, logs and MLflow)."""


def check_tracking_uri(uri: str, source: str) -> str:
    """Refuse ``user:password@`` in a tracking URI; return the URI.

    The configured URI is composed into params.yaml (which git and every stage's MLflow run
    keep) and the URI in use is logged. Credentials come from the environment instead:
    MLFLOW_TRACKING_USERNAME / MLFLOW_TRACKING_PASSWORD for a server (docs/cluster.md).
    """
    if urlparse(uri).password is not None:
        raise TrackingUriError(
            f"{source}: the tracking URI holds a password; put the credentials in "
            "MLFLOW_TRACKING_USERNAME/MLFLOW_TRACKING_PASSWORD (an environment file, docs/cluster.md)"
        )
    return uri


def default_tracking_uri(root: Path, configured: str) -> str:
    """``MLFLOW_TRACKING_URI`` > configured > sqlite at the project root (absolute path)."""
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return check_tracking_uri(env, "MLFLOW_TRACKING_URI")
    if configured:
        return check_tracking_uri(configured, "tracking.tracking_uri")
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
    return {
        name: (value if isinstance(value, str) else json.dumps(value))[:_PARAM_VALUE_MAX]
        for name, value in leaves(tree, prefix).items()
    }


def numeric_leaves(tree: Mapping[str, Any], prefix: str = "") -> dict[str, float]:
    """MLflow metrics: dotted keys, numbers only."""
    return {
        name: float(value)
        for name, value in leaves(tree, prefix).items()
        if isinstance(value, (int, float)) and not isinstance(value, bool)
    }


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
    stage of one ``dvc repro`` / ``dvc exp run`` is its child) identifies the invocation, by
    its pid and start time (clock ticks since boot on Linux: a key in epoch seconds changed
    when the wall clock was stepped mid-run, and the later stages made a second parent).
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
                start = start_time(proc.pid)
                return None if start is None else f"dvc-{proc.pid}-{start}"
            proc = proc.parent()
    except (psutil.Error, OSError):
        return None
    return None


def _group_owner_tags(group: str) -> dict[str, str]:
    """Owner tags of a pipeline run: the `dvc` process of the group (``dvc-<pid>-<start>``),
    which outlives its stages; a group named by SURFGRASP_RUN_GROUP has no known owner."""
    parts = group.split("-")
    if len(parts) == 3 and parts[0] == "dvc" and parts[1].isdigit() and parts[2].isdigit():
        return {
            "surfgrasp.host": Owner.current().host,
            "surfgrasp.pid": parts[1],
            "surfgrasp.pid_start": parts[2],
        }
    return {}


class MlflowRun:
    """A stage's MLflow run; metrics are buffered and sent in batches."""

    def __init__(self, uri: str, experiment: str, stage: str, root: Path, artifact_root: Path):
        self.client = open_client(uri)
        self.uri = uri
        self.experiment_id = ensure_experiment(self.client, experiment, artifact_root)
        self.stage = stage
        self.root = root
        self._metrics: list[Any] = []
        self.ended = False
        end_stale_runs(self.client, self.experiment_id)
        explicit = os.environ.get(PARENT_ENV) or None
        parent = explicit or self._parent_run_id()
        self._owns_parent = explicit is None
        tags = {"surfgrasp.stage": stage, "surfgrasp.role": "stage", **owner_tags()}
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
        # Check-then-create under the lock: stages of one invocation started together
        # (parallel `dvc repro` workers, a test) must find one parent, not make one each.
        with store_lock(self.uri):
            found = self.client.search_runs(
                [self.experiment_id],
                filter_string=f"tags.`surfgrasp.group` = '{group}' and tags.`surfgrasp.role` = 'pipeline'",
                max_results=1,
            )
            if found:  # running again while one of its stages runs (a kill leaves it so)
                self.client.update_run(found[0].info.run_id, status="RUNNING")
                return found[0].info.run_id
            tags = {
                "surfgrasp.group": group,
                "surfgrasp.role": "pipeline",
                **self._common_tags(),
                **_group_owner_tags(group),
            }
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
        """End the run (FINISHED, FAILED or KILLED) and, for a run of its own, the parent."""
        if self.ended:
            return
        self.ended = True
        try:
            self.flush()
        finally:
            self.client.set_terminated(self.run_id, status)
            if self.parent_run_id and self._owns_parent:
                self.client.set_terminated(self.parent_run_id, status)


def ensure_experiment(client: Any, name: str, artifact_root: Path) -> str:
    """Get or create the experiment; tolerate another process creating it first.

    A local store keeps artifacts in ``artifact_root``; a tracking server chooses its own
    artifact location (proxied artifacts), which every client can reach through it.
    """
    # The first call opens (and for a fresh sqlite file, creates and migrates) the store:
    # under the lock, so concurrent first users never race on creating its tables.
    with store_lock(str(client.tracking_uri)):
        found = client.get_experiment_by_name(name)
        if found is not None:
            return found.experiment_id
        remote = str(client.tracking_uri).startswith(("http://", "https://", "databricks"))
        location = None if remote else artifact_root.resolve().as_uri()
        try:
            return client.create_experiment(name, artifact_location=location)
        except Exception:  # another host won the race (the lock is per host); use its experiment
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
