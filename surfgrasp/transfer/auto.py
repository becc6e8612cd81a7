"""Best-surface transfer (`--surface auto`): fit every given surface model to one cloud and
keep the grasp of the lowest fit error.

Used by `surfgrasp transfer` and `surfgrasp try`; the fit errors of different surface
models are compared as they are (one threshold, ``transfer.max_fit_error``, accepts them all).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np
import torch

from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.ours import transfer_ours
from surfgrasp.transfer.result import GraspResult
from surfgrasp.transfer.surface_model import SurfaceModel

log = logging.getLogger(__name__)


def transfer_best(
    models: Mapping[str, SurfaceModel],
    cloud_W: np.ndarray,
    cfg: TransferConfig,
    seed: int,
    pregrasp_offset_m: float,
    device: str = "cpu",
) -> GraspResult:
    """The lowest-fit-error grasp of ``models`` (surface -> model) on ``cloud_W`` (N, 3) in W.

    Every model is fitted with a generator seeded with ``seed``, so the result of one
    surface does not depend on which others are tried; ties keep the first surface.
    """
    if not models:
        raise ValueError("transfer_best needs at least one surface model")
    best: GraspResult | None = None
    for surface, sm in models.items():
        res, _ = transfer_ours(
            sm, cloud_W, cfg, torch.Generator().manual_seed(seed), pregrasp_offset_m, device=device
        )
        log.info("surface %s: fit error %.4f", surface, res.fit_error)
        if best is None or res.fit_error < best.fit_error:
            best = res
    assert best is not None
    return best
