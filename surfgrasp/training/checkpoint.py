"""Training checkpoints without pickle: safetensors for tensors, JSON for everything else.

A checkpoint at step s is ``ckpt_<s>.safetensors`` + ``ckpt_<s>.json``; ``latest.json``
names the newest complete one and is replaced last, so an interrupted write never
corrupts the previous checkpoint. Optimizer state dicts are flattened: tensors go to the
safetensors file as ``<name>.state.<param index>.<key>``, the rest to JSON.
"""

from __future__ import annotations

import json
import logging
import shutil
from dataclasses import dataclass
from pathlib import Path

import torch
from safetensors.torch import load_file

from surfgrasp import io
from surfgrasp.models.io import atomic_save_json, atomic_save_tensors

log = logging.getLogger(__name__)

LATEST = "latest.json"


@dataclass
class Checkpoint:
    """Contents of one checkpoint."""

    step: int
    tensors: dict[str, torch.Tensor]
    """Flat tensor dict: ``<module>.<key>``, ``<opt>.state.<i>.<key>``, ``rng.<name>``, extras."""
    meta: dict
    """JSON part: step, optimizer param groups and non-tensor state, user scalars."""


def _flatten_optimizer(name: str, sd: dict, tensors: dict, meta: dict) -> None:
    scalars: dict[str, dict] = {}
    for idx, st in sd["state"].items():
        for k, v in st.items():
            if torch.is_tensor(v):
                tensors[f"{name}.state.{idx}.{k}"] = v
            else:
                scalars.setdefault(str(idx), {})[k] = v
    meta[f"{name}.param_groups"] = sd["param_groups"]
    meta[f"{name}.state_scalars"] = scalars


def _unflatten_optimizer(name: str, tensors: dict, meta: dict) -> dict:
    state: dict[int, dict] = {}
    prefix = f"{name}.state."
    for key, v in tensors.items():
        if key.startswith(prefix):
            idx, k = key[len(prefix) :].split(".", 1)
            state.setdefault(int(idx), {})[k] = v
    for idx, st in meta.get(f"{name}.state_scalars", {}).items():
        state.setdefault(int(idx), {}).update(st)
    return {"state": state, "param_groups": meta[f"{name}.param_groups"]}


def save_checkpoint(
    directory: str | Path,
    step: int,
    modules: dict[str, torch.nn.Module],
    optimizers: dict[str, torch.optim.Optimizer],
    generators: dict[str, torch.Generator],
    extra_tensors: dict[str, torch.Tensor] | None = None,
    scalars: dict | None = None,
    keep: int = 2,
) -> Path:
    """Write a checkpoint for ``step`` and keep only the ``keep`` newest ones."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    tensors: dict[str, torch.Tensor] = {}
    meta: dict = {"step": step, "scalars": scalars or {}}
    for name, m in modules.items():
        tensors.update({f"{name}.{k}": v for k, v in m.state_dict().items()})
    for name, opt in optimizers.items():
        _flatten_optimizer(name, opt.state_dict(), tensors, meta)
    for name, g in generators.items():
        tensors[f"rng.{name}"] = g.get_state()
    tensors.update(extra_tensors or {})
    stem = f"ckpt_{step:09d}"
    atomic_save_tensors(tensors, d / f"{stem}.safetensors")
    atomic_save_json(meta, d / f"{stem}.json")
    atomic_save_json({"step": step, "stem": stem}, d / LATEST)
    for old in sorted(d.glob("ckpt_*.json"))[:-keep] if keep > 0 else []:
        old.unlink(missing_ok=True)
        old.with_suffix(".safetensors").unlink(missing_ok=True)
    return d / stem


def load_latest(directory: str | Path) -> Checkpoint | None:
    """The newest complete checkpoint in ``directory``, or None."""
    d = Path(directory)
    if not (d / LATEST).exists():
        return None
    stem = json.loads((d / LATEST).read_text())["stem"]
    meta = json.loads((d / f"{stem}.json").read_text())
    return Checkpoint(step=int(meta["step"]), tensors=load_file(str(d / f"{stem}.safetensors")), meta=meta)


def restore(
    ck: Checkpoint,
    modules: dict[str, torch.nn.Module],
    optimizers: dict[str, torch.optim.Optimizer],
    generators: dict[str, torch.Generator],
) -> None:
    """Load modules, optimizers and generator states from ``ck`` in place."""
    for name, m in modules.items():
        p = f"{name}."
        m.load_state_dict({k[len(p) :]: v for k, v in ck.tensors.items() if k.startswith(p)})
    for name, opt in optimizers.items():
        opt.load_state_dict(_unflatten_optimizer(name, ck.tensors, ck.meta))
    for name, g in generators.items():
        g.set_state(ck.tensors[f"rng.{name}"])


def guard_checkpoints(directory: Path, identity: list) -> None:
    """Drop checkpoints written for another identity (the caller's params and data) or by
    other code (``surfgrasp.hygiene.code_digest``, added here), so resuming never mixes runs:
    a stage that DVC reruns because its code changed starts afresh instead of resuming the
    old code's finished checkpoint."""
    from surfgrasp.hygiene import code_digest
    from surfgrasp.tracking.mlflow_run import params_hash

    key = params_hash({"identity": repr([*identity, code_digest()])})
    marker = directory / "run_key.txt"
    if directory.exists() and (not marker.is_file() or marker.read_text() != key):
        log.info("%s: checkpoints belong to other params, data or code; starting afresh", directory)
        shutil.rmtree(directory)
    directory.mkdir(parents=True, exist_ok=True)
    io.write_text(marker, key)
