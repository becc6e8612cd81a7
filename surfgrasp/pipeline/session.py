"""What every stage does around its work: load config, open MLflow run and Rerun trace.

A stage entry point stays a few lines::

    with stage_session("prepare", ["data.prepare"]) as s:
        metrics = prepare_objects(s.cfg.data.prepare, s.ws, s.trace)
        s.finish(metrics)
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from omegaconf import OmegaConf

from surfgrasp import hygiene, io, threads
from surfgrasp.artifacts import Workspace, find_root
from surfgrasp.config.compose import EXIT_BAD_CONFIG, ConfigError, load_params
from surfgrasp.config.schema import Config
from surfgrasp.tracking.mlflow_run import MlflowRun, NullRun, default_tracking_uri, numeric_leaves
from surfgrasp.tracking.trace import Trace

log = logging.getLogger(__name__)

# Set (to anything) to see the traceback of a stage's bad-config error, not one line.
TRACEBACK_ENV = "SURFGRASP_TRACEBACK"

# Larger traces stay in artifacts/traces only, so the MLflow store does not balloon.
_MAX_TRACE_ARTIFACT_BYTES = 50_000_000

# Stages whose work is the batched fit (many small tensors, threads do not pay): at most
# threads.FIT_THREADS torch and BLAS threads; every other stage gets the cores available
# (divided among a stage's pieces). A config's fixed count (train.torch_threads, ...) is set
# by the stage afterwards; SURFGRASP_THREADS or OMP_NUM_THREADS wins (surfgrasp/threads.py).
FIT_STAGES = frozenset({"transfer", "tune", "auto", "precision"})


def select(cfg: Config, keys: Sequence[str]) -> dict[str, Any]:
    """The config subtrees at dotted keys, as plain containers (the structured config is
    built once: it takes about 0.2 s)."""
    tree = OmegaConf.structured(cfg)
    out = {}
    for dotted in keys:
        node = OmegaConf.select(tree, dotted, throw_on_missing=True)
        if node is None:
            raise KeyError(f"config has no key '{dotted}'")
        out[dotted] = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
    return out


@dataclass
class StageSession:
    stage: str
    cfg: Config
    ws: Workspace
    run: MlflowRun | NullRun
    trace: Trace
    started: float = field(default_factory=time.perf_counter)

    def finish(self, metrics: Mapping[str, Any], metrics_name: str | None = None) -> None:
        """Write metrics/<name>.json (with wall time) and log it to MLflow."""
        metrics = {**metrics, "wall_s": round(time.perf_counter() - self.started, 3)}
        path = self.ws.metrics_file(metrics_name or self.stage)
        io.write_json(path, metrics)
        self.run.log_metrics(numeric_leaves(metrics))
        self.run.log_artifact(path, "metrics")
        log.info("%s: wrote %s", self.stage, path)


def setup_logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    for noisy in ("alembic", "mlflow", "urllib3", "git"):
        logging.getLogger(noisy).setLevel(logging.WARNING)


def open_run(cfg: Config, stage: str) -> MlflowRun | NullRun:
    if not cfg.tracking.mlflow:
        return NullRun()
    root = find_root()
    uri = default_tracking_uri(root, cfg.tracking.tracking_uri)
    return MlflowRun(uri, cfg.tracking.experiment, stage, root, root / "mlartifacts")


def stage_config(stage: str, ws: Workspace | None = None) -> Config:
    """params.yaml as the typed config; a bad one is one line on stderr and exit status 2."""
    ws = ws or Workspace.here()
    try:
        return load_params(ws.params_file)
    except (ConfigError, FileNotFoundError) as err:  # one line and exit 2, no traceback
        print(f"stage {stage}: error: {err}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_CONFIG) from None


@contextlib.contextmanager
def stage_session(
    stage: str, param_keys: Sequence[str], trace_name: str | None = None, dvc_stage: str | None = None
) -> Iterator[StageSession]:
    """Run one stage: params from params.yaml, an MLflow run, a trace; failures marked.

    ``dvc_stage``: the dvc.yaml stage this session is a piece of, where its name differs
    (``train_handle`` is a piece of ``train``); its outputs are the ones cleaned at start."""
    setup_logging()
    threads.limit_threads(cap=threads.FIT_THREADS if stage in FIT_STAGES else None)
    ws = Workspace.here()
    # Crash hygiene (surfgrasp/hygiene.py): SIGTERM unwinds like Ctrl-C, and what a killed
    # earlier run of this stage left beside its outputs goes before anything else happens.
    with hygiene.terminate_as_exception():
        hygiene.remove_stale_temporaries(ws.root, os.environ.get("DVC_STAGE") or dvc_stage or stage)
        cfg = stage_config(stage, ws)
        run = open_run(cfg, stage)
        trace: Trace | None = None
        try:
            params = select(cfg, param_keys)
            run.log_params(params)
            run.log_text(ws.params_file.read_text(encoding="utf-8"), "config/params.yaml")
            trace = Trace(ws.trace_file(trace_name or stage), f"surfgrasp_{stage}", cfg.tracking.rerun)
            yield StageSession(stage, cfg, ws, run, trace)
            closing, trace = trace, None  # a failure from here on must not close it twice
            closing.close()
            if closing.path.stat().st_size < _MAX_TRACE_ARTIFACT_BYTES:
                run.log_artifact(closing.path, "traces")
        except BaseException as exc:  # KILLED for SIGINT/SIGTERM, FAILED otherwise; re-raised
            if trace is not None:
                trace.close(ok=False)
            run.end(hygiene.end_status(exc))
            if isinstance(exc, ConfigError) and not os.environ.get(TRACEBACK_ENV):
                # A config value the stage cannot use (a missing or malformed input it names):
                # one line and exit 2, as a bad params.yaml; SURFGRASP_TRACEBACK=1 keeps it.
                print(f"stage {stage}: error: {exc}", file=sys.stderr)
                raise SystemExit(EXIT_BAD_CONFIG) from None
            raise
        run.end()
