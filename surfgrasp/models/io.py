"""Save / load a trained local-surface model: safetensors for tensors, JSON for config.

Files in the model directory: ``model.safetensors`` (network state), ``config.json``
(the :class:`ModelConfig` as a dict) and, when given, ``codes.safetensors`` (the
:class:`LatentCodes` state) plus ``codes.json`` (their sizes and options). No pickle.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from surfgrasp.artifacts import CODES_FILE, CODES_META_FILE, MODEL_FILE
from surfgrasp.artifacts import MODEL_CONFIG_FILE as CONFIG_FILE
from surfgrasp.models.config import EncodingConfig, HyperConfig, ModelConfig
from surfgrasp.models.local_surface import LatentCodes, LocalSurfaceModel


class ModelFileError(ValueError):
    """A model file that exists but cannot be used (corrupt, truncated, wrong shapes); the
    message names the file."""


def _one_line(err: BaseException) -> str:
    """The first line of an error message (torch's state-dict errors span many lines)."""
    lines = [ln.strip().rstrip(":") for ln in str(err).splitlines() if ln.strip()]
    return ": ".join(lines[:2]) if lines else type(err).__name__


def atomic_save_tensors(
    tensors: dict[str, torch.Tensor], path: Path, meta: dict[str, str] | None = None
) -> None:
    """Write a safetensors file via a temp file + os.replace (readers never see half a file)."""
    tmp = path.with_name(path.name + ".tmp")
    save_file({k: v.detach().contiguous().cpu() for k, v in tensors.items()}, str(tmp), metadata=meta)
    os.replace(tmp, path)


def atomic_save_json(obj: dict, path: Path) -> None:
    """Write JSON via a temp file + os.replace."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2))
    os.replace(tmp, path)


def config_from_dict(d: dict) -> ModelConfig:
    """Inverse of ``dataclasses.asdict`` for :class:`ModelConfig`."""
    d = dict(d)
    enc = EncodingConfig(**d.pop("encoding", {}))
    hyper = HyperConfig(**d.pop("hyper", {}))
    return ModelConfig(encoding=enc, hyper=hyper, **d)


def save_model(directory: str | Path, model: LocalSurfaceModel, codes: LatentCodes | None = None) -> None:
    """Save the model (and optionally its training codes) into ``directory``."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    atomic_save_tensors(model.state_dict(), out / MODEL_FILE)
    atomic_save_json(dataclasses.asdict(model.cfg), out / CONFIG_FILE)
    if codes is not None:
        r = codes.refine
        atomic_save_tensors(codes.state_dict(), out / CODES_FILE)
        meta = {
            "n": codes.n,
            "code_dim": codes.shape_codes.shape[1],
            "fix_pose": r.fix_pose,
            "fix_scale": r.fix_scale,
            "anchor": r.anchor,
        }
        atomic_save_json(meta, out / CODES_META_FILE)


def load_model(directory: str | Path, device: str | torch.device = "cpu") -> LocalSurfaceModel:
    """Load a model saved by :func:`save_model`; predictions are identical.

    Raises ModelFileError naming the file for a config.json that does not describe a model,
    an unreadable or truncated model.safetensors, weights whose shapes do not match the
    config, or non-finite weights.
    """
    d = Path(directory)
    cfg_path, weights_path = d / CONFIG_FILE, d / MODEL_FILE
    try:
        cfg = config_from_dict(json.loads(cfg_path.read_text()))
        model = LocalSurfaceModel(cfg)
    except (ValueError, TypeError, KeyError, AttributeError, RuntimeError) as err:  # JSON, fields, sizes
        raise ModelFileError(f"{cfg_path}: not a usable model config ({_one_line(err)})") from err
    try:
        state = load_file(str(weights_path))
    except (SafetensorError, OSError, ValueError) as err:
        why = _one_line(err)
        raise ModelFileError(f"{weights_path}: unreadable or truncated safetensors file ({why})") from err
    bad = [k for k, v in state.items() if v.is_floating_point() and not bool(torch.isfinite(v).all())]
    if bad:
        raise ModelFileError(f"{weights_path}: tensor '{bad[0]}' holds NaN or infinite weights")
    try:
        model.load_state_dict(state)
    except RuntimeError as err:  # missing / unexpected keys, size mismatches
        raise ModelFileError(f"{weights_path} does not match {cfg_path} ({_one_line(err)})") from err
    return model.to(device)


def load_codes(directory: str | Path, device: str | torch.device = "cpu") -> LatentCodes | None:
    """Load the training codes saved with the model, or None when there are none."""
    d = Path(directory)
    if not (d / CODES_FILE).exists():
        return None
    meta = json.loads((d / CODES_META_FILE).read_text())
    codes = LatentCodes(
        meta["n"],
        meta["code_dim"],
        fix_pose=meta["fix_pose"],
        fix_scale=meta["fix_scale"],
        anchor=meta["anchor"],
    )
    codes.load_state_dict(load_file(str(d / CODES_FILE)))
    return codes.to(device)
