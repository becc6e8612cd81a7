"""Our transfer: fit the frozen surface model from candidate frames, keep the best fit.

i T_W_G = i T_W_Cj i T_Cj_A T_A_G, with the similarity T_Cj_A = inv(H_A_Cj) reduced to its
rigid part so the gripper's axes stay orthonormal; the fitted scale sets the opening.
With ``transfer.fit.scale_prior: measured`` the scale codes start at, and are pulled
towards, the cloud's size relative to the anchor's instead of the anchor's own size.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch

from surfgrasp.geometry.grasp import rigid_part, units_to_metres
from surfgrasp.training.config import ScalePrior
from surfgrasp.training.fitting import FitResult, SnapshotFn, fit_candidates
from surfgrasp.transfer.candidates import candidate_frames, metres_to_units, relative_size
from surfgrasp.transfer.cloud import cloud_features
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.result import GraspResult, pregrasp
from surfgrasp.transfer.surface_model import SurfaceModel


def fitted_scale(fit: FitResult, j: int) -> float:
    """Size of the observed surface relative to the anchor's: 1 / cbrt(prod C_j)."""
    return float(fit.scale[j].abs().prod().item() ** (-1.0 / 3.0))


def measured_scale_code(sm: SurfaceModel, cloud_W: np.ndarray, cfg: TransferConfig) -> float | None:
    """The isotropic scale code 1 / s of ``transfer.fit.scale_prior: measured``, with s the
    cloud's size relative to the anchor's: the cube root of radial^2 x height, the ratios
    (candidates.py ``relative_size``) that place the candidates. None under ``anchor`` or when
    the anchor's size is unknown (the scale codes then centre on 1)."""
    if cfg.fit.scale_prior != ScalePrior.measured or sm.anchor_features is None:
        return None
    r, h = relative_size(cloud_features(cloud_W, cfg.candidates.size_quantile), sm.anchor_features)
    return float((r * r * h) ** (-1.0 / 3.0))


def grasp_from_frame(sm: SurfaceModel, T_W_A_units: np.ndarray) -> np.ndarray:
    """T_W_G (4, 4) metres of a model frame T_W_A in model units (a similarity): its rigid
    part in metres, then T_A_G."""
    return rigid_part(units_to_metres(np.asarray(T_W_A_units, np.float64), sm.metres_per_unit)) @ sm.T_A_G


def grasp_from_fit(sm: SurfaceModel, fit: FitResult, j: int) -> np.ndarray:
    """T_W_G (4, 4) metres of fitted candidate j."""
    return grasp_from_frame(sm, fit.T_C0_A[j].double().numpy())


def transfer_ours(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    cfg: TransferConfig,
    generator: torch.Generator,
    pregrasp_offset_m: float,
    device: str = "cpu",
    tracer: Callable[[np.ndarray], SnapshotFn] | None = None,
    snapshot_every: int = 0,
) -> tuple[GraspResult, FitResult]:
    """Grasp on a cloud (N, 3) in W [m]; all candidates are fitted in one batch.

    ``tracer(T_W_C (K, 4, 4))`` may return a snapshot callback, called every
    ``snapshot_every`` fitting steps (trace drawing; not timed separately).
    """
    t0 = time.perf_counter()
    T_W_C = candidate_frames(
        sm.T_O_D, sm.T_A_G, sm.anchor_features, sm.anchor_points, cloud_W, cfg.candidates
    )
    on_snapshot = tracer(T_W_C) if tracer is not None else None
    return fit_grasp(
        sm,
        cloud_W,
        metres_to_units(T_W_C, sm.metres_per_unit),
        cfg,
        generator,
        pregrasp_offset_m,
        device=device,
        on_snapshot=on_snapshot,
        snapshot_every=snapshot_every,
        t0=t0,
    )


def fit_grasp(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    T_W_C_units: np.ndarray,
    cfg: TransferConfig,
    generator: torch.Generator,
    pregrasp_offset_m: float,
    scale0: torch.Tensor | None = None,
    device: str = "cpu",
    on_snapshot: SnapshotFn | None = None,
    snapshot_every: int = 0,
    t0: float | None = None,
) -> tuple[GraspResult, FitResult]:
    """Ours from given candidate frames T_W_C (K, 4, 4) in model units (initial scale codes
    ``scale0`` (K, 3), ones by default, times the measured scale code of
    :func:`measured_scale_code` when ``cfg.fit.scale_prior`` is ``measured``, which then also
    centres the scale regulariser); ``t0``: when the timed work began (now)."""
    t0 = time.perf_counter() if t0 is None else t0
    mpu = sm.metres_per_unit
    T_units = torch.tensor(np.asarray(T_W_C_units), dtype=torch.float32)
    code = measured_scale_code(sm, cloud_W, cfg)
    prior = None
    if code is not None:
        K = len(T_units)
        base = torch.ones(K, 3) if scale0 is None else torch.as_tensor(scale0, dtype=torch.float32)
        scale0, prior = base * code, torch.full((K, 3), code)
    fit = fit_candidates(
        sm.net,
        cloud_W / mpu,
        T_units,
        cfg.fit,
        generator,
        scale0=scale0,
        device=device,
        on_snapshot=on_snapshot,
        snapshot_every=snapshot_every,
        scale_prior=prior,
    )
    j = fit.best
    T_W_G = grasp_from_fit(sm, fit, j)
    err = float(fit.errors[j])
    s = fitted_scale(fit, j)
    res = GraspResult(
        "ours",
        sm.surface,
        T_W_G,
        pregrasp(T_W_G, pregrasp_offset_m),
        min(sm.opening_m * s, cfg.max_opening_m),
        err,
        bool(err <= cfg.max_fit_error),
        time.perf_counter() - t0,
        {
            "candidate": j,
            "candidates": len(T_units),
            "scale": s,
            "prior_size": 1.0 if code is None else 1.0 / code,
            "fit_time_s": fit.wall_time_s,
        },
    )
    return with_cloud_opening(res, cloud_W, cfg.opening, cfg.max_opening_m), fit
