"""Our transfer: fit the frozen surface model from candidate frames, keep the best fit
(or, under ``transfer.select: feasible``, the best whose grasp passes the cloud checks).

i T_W_G = i T_W_Cj i T_Cj_A T_A_G, with the similarity T_Cj_A = inv(H_A_Cj) reduced to its
rigid part so the gripper's axes stay orthonormal; the fitted scale sets the opening.
With ``transfer.fit.scale_prior: measured`` the scale codes start at, and are pulled
towards, the cloud's size relative to the anchor's instead of the anchor's own size.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from surfgrasp.geometry.grasp import rigid_part, units_to_metres
from surfgrasp.training.config import ScalePrior
from surfgrasp.training.fitting import FitProblem, FitResult, SnapshotFn, fit_many
from surfgrasp.transfer.candidates import candidate_frames, metres_to_units, relative_size
from surfgrasp.transfer.cloud import cloud_features
from surfgrasp.transfer.config import Select, TransferConfig
from surfgrasp.transfer.feasibility import grasp_feasibility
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


@dataclass
class OursRequest:
    """One call of :func:`transfer_ours` for :func:`transfer_ours_many`."""

    sm: SurfaceModel
    cloud_W: np.ndarray
    cfg: TransferConfig
    generator: torch.Generator
    pregrasp_offset_m: float
    tracer: Callable[[np.ndarray], SnapshotFn] | None = None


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
    request = OursRequest(sm, cloud_W, cfg, generator, pregrasp_offset_m, tracer)
    return transfer_ours_many([request], device, snapshot_every, batch=1)[0]


def transfer_ours_many(
    requests: Sequence[OursRequest], device: str = "cpu", snapshot_every: int = 0, batch: int = 8
) -> list[tuple[GraspResult, FitResult]]:
    """:func:`transfer_ours` of each request, up to ``batch`` clouds of the same model and
    ``cfg.fit`` fitted in one optimisation (training/fitting.py ``fit_many``: the result of
    each is that of its fit alone up to float rounding). A result's ``time_s`` is its own
    candidate sampling and grasp read-out plus its share of the batch's fitting."""
    out: list[tuple[GraspResult, FitResult] | None] = [None] * len(requests)
    started, prepared = [], []
    for r in requests:
        t0 = time.perf_counter()
        T_W_C = candidate_frames(
            r.sm.T_O_D, r.sm.T_A_G, r.sm.anchor_features, r.sm.anchor_points, r.cloud_W, r.cfg.candidates
        )
        on_snapshot = r.tracer(T_W_C) if r.tracer is not None else None
        prepared.append(
            _problem(
                r.sm,
                r.cloud_W,
                metres_to_units(T_W_C, r.sm.metres_per_unit),
                r.cfg,
                r.generator,
                None,
                on_snapshot,
            )
        )
        started.append(time.perf_counter() - t0)
    groups: list[list[int]] = []
    for i, r in enumerate(requests):
        g = next(
            (
                g
                for g in groups
                if len(g) < batch and requests[g[0]].sm is r.sm and requests[g[0]].cfg.fit == r.cfg.fit
            ),
            None,
        )
        if g is None:
            groups.append([i])
        else:
            g.append(i)
    for g in groups:
        r0 = requests[g[0]]
        fits = fit_many(r0.sm.net, [prepared[i][0] for i in g], r0.cfg.fit, device, snapshot_every)
        for i, fit in zip(g, fits):
            r = requests[i]
            t0 = time.perf_counter() - started[i] - fit.wall_time_s
            out[i] = select_grasp(r.sm, r.cloud_W, r.cfg, fit, r.pregrasp_offset_m, prepared[i][1], t0), fit
    return out  # type: ignore[return-value]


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
    problem, code = _problem(sm, cloud_W, T_W_C_units, cfg, generator, scale0, on_snapshot)
    fit = fit_many(sm.net, [problem], cfg.fit, device, snapshot_every)[0]
    return select_grasp(sm, cloud_W, cfg, fit, pregrasp_offset_m, code, t0), fit


def _problem(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    T_W_C_units: np.ndarray,
    cfg: TransferConfig,
    generator: torch.Generator,
    scale0: torch.Tensor | None,
    on_snapshot: SnapshotFn | None,
) -> tuple[FitProblem, float | None]:
    """The fit of candidate frames T_W_C (model units) on the cloud, and the measured scale
    code (None under ``scale_prior: anchor``)."""
    T_units = torch.tensor(np.asarray(T_W_C_units), dtype=torch.float32)
    code = measured_scale_code(sm, cloud_W, cfg)
    prior = None
    if code is not None:
        K = len(T_units)
        base = torch.ones(K, 3) if scale0 is None else torch.as_tensor(scale0, dtype=torch.float32)
        scale0, prior = base * code, torch.full((K, 3), code)
    return FitProblem(cloud_W / sm.metres_per_unit, T_units, generator, scale0, prior, on_snapshot), code


def candidate_order(fit: FitResult) -> list[int]:
    """The candidates with a finite fit error, lowest first (none: the best alone)."""
    err = fit.errors.double().numpy()
    order = [int(j) for j in np.argsort(err, kind="stable") if np.isfinite(err[j])]
    return order or [int(fit.best)]


def select_grasp(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    cfg: TransferConfig,
    fit: FitResult,
    pregrasp_offset_m: float,
    code: float | None = None,
    t0: float | None = None,
) -> GraspResult:
    """Our grasp from a finished fit under ``cfg.select``: the best candidate's (``best``), or
    the lowest-error candidate whose grasp passes transfer/feasibility.py on the cloud with its
    opening and the pre-grasp approach (``feasible``; none passes: the best's). ``code``: the
    measured scale code (:func:`measured_scale_code`, for the result's ``extra``); ``t0``: when
    the timed work began (now)."""
    t0 = time.perf_counter() if t0 is None else t0
    picked = _grasp_at(sm, cloud_W, cfg, fit, int(fit.best), code, pregrasp_offset_m)
    feasible = None
    if cfg.select == Select.feasible:
        for j in candidate_order(fit):
            res = picked if j == fit.best else _grasp_at(sm, cloud_W, cfg, fit, j, code, pregrasp_offset_m)
            check = grasp_feasibility(
                cloud_W, res.T_world_grasp, res.opening_m, pregrasp_offset_m, cfg.feasibility
            )
            if check.feasible:
                picked, feasible = res, True
                break
        else:
            feasible = False
    extra = {**picked.extra, "select": cfg.select.value}
    if feasible is not None:
        extra["select_feasible"] = feasible  # False: no candidate passed, the best's grasp
    return replace(picked, time_s=time.perf_counter() - t0, extra=extra)


def _grasp_at(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    cfg: TransferConfig,
    fit: FitResult,
    j: int,
    code: float | None,
    pregrasp_offset_m: float,
) -> GraspResult:
    """Candidate j's grasp: its frame, opening and acceptance (``time_s`` set by the caller)."""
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
        0.0,
        {
            "candidate": j,
            "best_candidate": int(fit.best),
            "candidates": len(fit.errors),
            "scale": s,
            "prior_size": 1.0 if code is None else 1.0 / code,
            "fit_time_s": fit.wall_time_s,
        },
    )
    return with_cloud_opening(res, cloud_W, cfg.opening, cfg.max_opening_m)
