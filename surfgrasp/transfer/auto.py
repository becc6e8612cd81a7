"""Best-surface transfer (`--surface auto`): fit every surface model to one cloud, check
each best grasp on the cloud, and pick one surface by a rule.

Raw fit errors of different surface models are not comparable: a handle model can fit a
box's edge with a lower error than the cylinder model fits its side. Stage `auto` therefore
calibrates each model on val (pipeline/auto.py): every surface's best grasp on every val
object is lift-tested, and a logistic model per surface gives the chance that a grasp with
a given fit error and feasibility lifts, ``p = sigmoid(a + b log(fit error) + c feasible)``.
The rules (``AutoRule``):

- ``calibrated``: the surface with the highest p (ties: the lower fit error);
- ``raw``: the lowest fit error, as the errors come;
- ``_feasible``: only surfaces whose grasp passes transfer/feasibility.py (material between
  the pads, a clear approach) take part, unless none does.

Under every rule a grasp whose fit error is over ``max_fit_error`` (no grasp) is picked
only when no surface has one under it.

Stage `auto` writes artifacts/auto/calibration.json with the calibrations and the rule it
chose on val; the CLI reads it from the project. Without it (or for a surface it does not
calibrate) a calibrated rule falls back to its raw twin, with a warning.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from surfgrasp import io
from surfgrasp.transfer.config import AutoRule, FeasibilityConfig, TransferConfig
from surfgrasp.transfer.feasibility import Feasibility, grasp_feasibility
from surfgrasp.transfer.ours import transfer_ours
from surfgrasp.transfer.result import GraspResult
from surfgrasp.transfer.surface_model import SurfaceModel

log = logging.getLogger(__name__)

FORMAT = "surfgrasp.auto.calibration/1"
MIN_ERROR = 1e-6  # fit errors are clipped to this before the log
INTERCEPT_RIDGE = 1e-2  # keeps the intercept finite when a surface's val lifts all agree


class CalibrationError(ValueError):
    """artifacts/auto/calibration.json is missing a field or holds a value that is not allowed."""


@dataclass(frozen=True)
class Logistic:
    """P(lift | fit error e, feasible f) = sigmoid(a + b log e + c f), f 1 for a grasp that
    passes transfer/feasibility.py and 0 otherwise; fitted on ``n`` val grasps."""

    a: float
    b: float
    c: float
    n: int
    successes: int

    def p(self, fit_error: float, feasible: bool) -> float:
        if not math.isfinite(fit_error):
            return 0.0
        z = self.a + self.b * math.log(max(fit_error, MIN_ERROR)) + self.c * float(feasible)
        return 1.0 / (1.0 + math.exp(-z)) if z > -700 else 0.0

    def to_json(self) -> dict:
        return {"a": self.a, "b": self.b, "c": self.c, "n": self.n, "successes": self.successes}


def fit_logistic(
    fit_errors: Sequence[float], feasible: Sequence[bool], success: Sequence[bool], ridge: float
) -> Logistic:
    """Penalised maximum-likelihood logistic regression of ``success`` on log fit error and
    feasibility (Newton's method on standardised features, ``ridge`` on both slopes; a
    feature that does not vary gets slope 0). Non-finite errors are left out."""
    e = np.asarray(fit_errors, dtype=np.float64)
    y = np.asarray(success, dtype=np.float64)
    f = np.asarray(feasible, dtype=np.float64)
    keep = np.isfinite(e)
    if not keep.any():
        raise ValueError("fit_logistic needs at least one finite fit error")
    raw = np.stack([np.log(np.maximum(e[keep], MIN_ERROR)), f[keep]], axis=1)
    y = y[keep]
    mu, sd = raw.mean(axis=0), raw.std(axis=0)
    scale = np.where(sd > 0, sd, 1.0)
    X = np.concatenate([np.ones((len(y), 1)), np.where(sd > 0, (raw - mu) / scale, 0.0)], axis=1)
    penalty = np.diag([INTERCEPT_RIDGE, ridge, ridge])
    w = np.zeros(3)
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(-(X @ w)))
        grad = X.T @ (p - y) + penalty @ w
        H = X.T @ (X * (p * (1 - p))[:, None]) + penalty + 1e-12 * np.eye(3)
        step = np.linalg.solve(H, grad)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    slopes = np.where(sd > 0, w[1:] / scale, 0.0)
    a = float(w[0] - slopes @ np.where(sd > 0, mu, 0.0))
    return Logistic(a, float(slopes[0]), float(slopes[1]), len(y), int(y.sum()))


@dataclass
class Calibration:
    """Per surface its logistic model, and the rule stage `auto` chose on val."""

    surfaces: dict[str, Logistic]
    rule: AutoRule

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "rule": self.rule.value,
            "surfaces": {s: m.to_json() for s, m in sorted(self.surfaces.items())},
        }


def read_calibration(path: Path) -> Calibration:
    """Load and check calibration.json (a CalibrationError names the file and the bad value)."""
    d = io.read_json(path)
    if d.get("format") != FORMAT:
        raise CalibrationError(f"{path}: format {d.get('format')!r}, expected {FORMAT!r}")
    rules = [r.value for r in AutoRule]
    if d.get("rule") not in rules:
        raise CalibrationError(f"{path}: rule {d.get('rule')!r}; allowed: {', '.join(rules)}")
    surfaces = {}
    for s, m in (d.get("surfaces") or {}).items():
        vals = [m.get(k) for k in ("a", "b", "c", "n", "successes")] if isinstance(m, dict) else [None]
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
            raise CalibrationError(
                f"{path}: surface {s!r} needs finite numbers a, b, c, n, successes; got {m!r}"
            )
        surfaces[s] = Logistic(float(m["a"]), float(m["b"]), float(m["c"]), int(m["n"]), int(m["successes"]))
    return Calibration(surfaces, AutoRule(d["rule"]))


@dataclass
class SurfaceFit:
    """One surface's best grasp on the cloud, its checks and its calibrated chance."""

    surface: str
    result: GraspResult
    feasibility: Feasibility
    p_success: float | None  # None: no calibration for this surface

    def to_json(self) -> dict:
        err = self.result.fit_error
        return {
            "fit_error": float(err) if math.isfinite(err) else None,
            "accepted": bool(self.result.accepted),
            "p_success": None if self.p_success is None else round(float(self.p_success), 6),
            **self.feasibility.to_json(),
        }


def effective_rule(rule: AutoRule, fits: Sequence[SurfaceFit]) -> AutoRule:
    """``rule``, or its raw twin where some surface has no calibration."""
    if rule in (AutoRule.calibrated, AutoRule.calibrated_feasible) and any(f.p_success is None for f in fits):
        missing = sorted(f.surface for f in fits if f.p_success is None)
        raw = AutoRule.raw_feasible if rule is AutoRule.calibrated_feasible else AutoRule.raw
        log.warning(
            "auto: no calibration for %s (run `dvc repro auto`): rule %s", ", ".join(missing), raw.value
        )
        return raw
    return rule


def pick(fits: Sequence[SurfaceFit], rule: AutoRule) -> int:
    """Index of the surface that ``rule`` picks (see the module docstring); ties: the first."""
    if not fits:
        raise ValueError("pick needs at least one surface fit")
    pool = list(range(len(fits)))
    if rule in (AutoRule.calibrated_feasible, AutoRule.raw_feasible):
        pool = [i for i in pool if fits[i].feasibility.feasible] or pool
    pool = [i for i in pool if fits[i].result.accepted] or pool  # a grasp over the threshold is none

    def err(i: int) -> float:
        e = fits[i].result.fit_error
        return e if math.isfinite(e) else math.inf

    if rule in (AutoRule.calibrated_feasible, AutoRule.calibrated):
        return min(pool, key=lambda i: (-(fits[i].p_success or 0.0), err(i)))
    return min(pool, key=err)


def surface_fit(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    cfg: TransferConfig,
    seed: int,
    pregrasp_offset_m: float,
    feasibility: FeasibilityConfig,
    calibration: Calibration | None,
    device: str = "cpu",
) -> SurfaceFit:
    """Ours with one surface model, its grasp checked on the cloud and calibrated."""
    res, _ = transfer_ours(
        sm, cloud_W, cfg, torch.Generator().manual_seed(seed), pregrasp_offset_m, device=device
    )
    return checked_fit(sm.surface, cloud_W, res, pregrasp_offset_m, feasibility, calibration)


def checked_fit(
    surface: str,
    cloud_W: np.ndarray,
    res: GraspResult,
    pregrasp_offset_m: float,
    feasibility: FeasibilityConfig,
    calibration: Calibration | None,
) -> SurfaceFit:
    """Our grasp ``res`` with one surface model, checked on the cloud and calibrated."""
    feas = grasp_feasibility(cloud_W, res.T_world_grasp, res.opening_m, pregrasp_offset_m, feasibility)
    model = calibration.surfaces.get(surface) if calibration is not None else None
    p = model.p(res.fit_error, feas.feasible) if model is not None else None
    return SurfaceFit(surface, res, feas, p)


def transfer_best(
    models: Mapping[str, SurfaceModel],
    cloud_W: np.ndarray,
    configs: Mapping[str, TransferConfig],
    seed: int,
    pregrasp_offset_m: float,
    rule: AutoRule,
    feasibility: FeasibilityConfig,
    calibration: Calibration | None = None,
    device: str = "cpu",
) -> GraspResult:
    """The grasp of the surface that ``rule`` (``calibration.rule`` where a calibration is
    given) picks among ``models`` (surface -> model) on ``cloud_W`` (N, 3) in W, each
    fitted with its ``configs[surface]`` and a generator seeded with ``seed`` (so one
    surface's result does not depend on which others are tried). The grasp's ``extra``
    names the rule applied (``auto_rule``) and every surface's fit (``surfaces``)."""
    if not models:
        raise ValueError("transfer_best needs at least one surface model")
    fits = [
        surface_fit(sm, cloud_W, configs[s], seed, pregrasp_offset_m, feasibility, calibration, device)
        for s, sm in models.items()
    ]
    for f in fits:
        log.info(
            "surface %s: fit error %.4f, p %s, %s",
            f.surface,
            f.result.fit_error,
            "-" if f.p_success is None else f"{f.p_success:.3f}",
            "feasible" if f.feasibility.feasible else "not feasible",
        )
    applied = effective_rule(calibration.rule if calibration is not None else rule, fits)
    best = fits[pick(fits, applied)]
    extra = {
        **best.result.extra,
        "auto_rule": applied.value,
        "surfaces": {f.surface: f.to_json() for f in fits},
    }
    return replace(best.result, extra=extra)
