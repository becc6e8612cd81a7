"""Our transfer: fit the frozen surface model from candidate frames, keep the best fit.

i T_W_G = i T_W_Cj i T_Cj_A T_A_G, with the similarity T_Cj_A = inv(H_A_Cj) reduced to its
rigid part so the gripper's axes stay orthonormal; the fitted scale sets the opening.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch

from surfgrasp.geometry.grasp import rigid_part, units_to_metres
from surfgrasp.training.fitting import FitResult, SnapshotFn, fit_candidates
from surfgrasp.transfer.candidates import candidate_frames, metres_to_units
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.result import GraspResult, pregrasp
from surfgrasp.transfer.surface_model import SurfaceModel


def fitted_scale(fit: FitResult, j: int) -> float:
    """Size of the observed surface relative to the anchor's: 1 / cbrt(prod C_j)."""
    return float(fit.scale[j].abs().prod().item() ** (-1.0 / 3.0))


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
    ``scale0`` (K, 3), ones by default); ``t0``: when the timed work began (now)."""
    t0 = time.perf_counter() if t0 is None else t0
    mpu = sm.metres_per_unit
    T_units = torch.tensor(np.asarray(T_W_C_units), dtype=torch.float32)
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
        {"candidate": j, "candidates": len(T_units), "scale": s, "fit_time_s": fit.wall_time_s},
    )
    return with_cloud_opening(res, cloud_W, cfg.opening, cfg.max_opening_m), fit
