"""Crash hygiene at a stage's start: what a killed earlier run of the same stage left behind.

A run killed with SIGKILL (or by the machine going down) leaves the hidden temporaries of
its atomic writers (surfgrasp/io.py) beside the outputs it was writing; DVC never trusts
them, but they take space for ever. The next start of the stage removes those of its own
declared outputs (dvc.yaml ``outs``, ``metrics``, ``plots``) whose owner is dead; other
stages' temporaries, and a live run's, are left alone. Stale MLflow runs are ended by
surfgrasp/tracking/mlflow_run.py (``end_stale_runs``); a run stopped by SIGINT or SIGTERM
ends as KILLED through ``terminate_as_exception`` and ``end_status``. Training checkpoints
(scratch, for resuming) carry ``code_digest`` in their identity, so a stage rerun because its
code changed starts afresh instead of resuming the old code's training.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from surfgrasp import io

log = logging.getLogger(__name__)

_OUTPUT_KINDS = ("outs", "metrics", "plots")


def code_digest(package: Path | None = None) -> str:
    """SHA-256 of every Python source of the package (default: surfgrasp), names and contents.

    Part of each training's checkpoint identity (``surfgrasp.training.checkpoint.guard_checkpoints``):
    a stage that DVC reruns because its code changed must not resume from the checkpoints the
    old code wrote, or it would hand back the old code's model as the new one's."""
    root = Path(package) if package is not None else Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def _paths(entries: Any) -> list[str]:
    out = []
    for entry in entries or []:
        if isinstance(entry, str):
            out.append(entry)
        elif isinstance(entry, dict):
            out.extend(str(k) for k in entry)
    return out


def stage_outputs(root: Path, stage: str) -> list[Path]:
    """Declared outputs of ``stage`` in root/dvc.yaml.

    ``stage`` is DVC's name (``train``, ``train@handle``) or the session's (``train_handle``); a
    ``foreach`` over a list is expanded with ``${item}``. An unknown stage has none.
    """
    dvc_yaml = root / "dvc.yaml"
    if not dvc_yaml.is_file():
        return []
    stages = (yaml.safe_load(dvc_yaml.read_text(encoding="utf-8")) or {}).get("stages", {})
    for name, body in stages.items():
        if "foreach" in body and isinstance(body["foreach"], list):
            items = [(f"{name}@{item}", body.get("do", {}), str(item)) for item in body["foreach"]]
        else:
            items = [(name, body, None)]
        for full, spec, item in items:
            if stage not in (full, full.replace("@", "_")):
                continue
            paths = [p for kind in _OUTPUT_KINDS for p in _paths(spec.get(kind))]
            if item is not None:
                paths = [p.replace("${item}", item) for p in paths]
            return [root / p for p in paths]
    return []


def remove_stale_temporaries(root: Path, stage: str) -> list[Path]:
    """Remove the dead-owner temporaries next to ``stage``'s declared outputs."""
    removed = [p for out in stage_outputs(root, stage) for p in io.remove_stale_temporaries(out)]
    for path in removed:
        log.warning("%s: removed %s, left by a killed run", stage, path.relative_to(root))
    return removed


class StageTerminated(SystemExit):
    """SIGTERM arrived: unwinds the stage like Ctrl-C does (atomic writers drop their
    temporaries, the MLflow run ends as KILLED) and exits with 128 + the signal number."""

    def __init__(self, signum: int):
        super().__init__(128 + signum)
        self.signum = signum


def end_status(exc: BaseException) -> str:
    """MLflow status of a stage ended by ``exc``: KILLED for a signal, FAILED otherwise."""
    return "KILLED" if isinstance(exc, (KeyboardInterrupt, StageTerminated)) else "FAILED"


@contextlib.contextmanager
def terminate_as_exception() -> Iterator[None]:
    """Turn SIGTERM into StageTerminated in this process while the block runs.

    SIGINT already raises KeyboardInterrupt. Forked workers inherit the handler but not the
    block, so in them it falls back to the default action. Outside the main thread (where
    Python allows no handlers) nothing changes.
    """
    owner = os.getpid()

    def handler(signum: int, frame: Any) -> None:
        if os.getpid() != owner:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        raise StageTerminated(signum)

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
