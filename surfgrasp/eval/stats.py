"""Success-rate statistics of lift trials.

Trials of one object (its yaws) are not independent: an object the method cannot grasp
fails at every yaw. The Wilson interval counts trials and is kept only where they are
independent; a row's interval over objects is :func:`object_interval`, the Wilson score
interval at the design-effect sample size (Kish's design effect of a cluster sample,
1 + (m - 1) rho, with rho the one-way ANOVA intraclass correlation of the trials within
objects). Perfectly correlated yaws count once per object; independent ones once per trial.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

# z of a two-sided 95% interval
Z_95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (stays inside [0, 1], fine at 0 or n)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # At 0 or n successes one bound is exactly 0 or 1; computed, it is off by rounding.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def intraclass_correlation(groups: Sequence[Sequence[bool]]) -> float:
    """One-way ANOVA intraclass correlation of binary trials grouped by object, in [0, 1]
    (a negative estimate reads 0). Where it cannot be estimated (fewer than two objects,
    every trial alike) it is 1: the objects are the sample, the conservative reading."""
    groups = [list(map(float, g)) for g in groups if len(g)]
    k, n = len(groups), sum(len(g) for g in groups)
    if k < 2 or n <= k:
        return 1.0
    mean = sum(map(sum, groups)) / n
    means = [sum(g) / len(g) for g in groups]
    ssb = sum(len(g) * (m - mean) ** 2 for g, m in zip(groups, means))
    ssw = sum((x - m) ** 2 for g, m in zip(groups, means) for x in g)
    msb, msw = ssb / (k - 1), ssw / (n - k)
    m0 = (n - sum(len(g) ** 2 for g in groups) / n) / (k - 1)
    denom = msb + (m0 - 1) * msw
    if denom <= 0:
        return 1.0
    return min(1.0, max(0.0, (msb - msw) / denom))


def object_interval(groups: Sequence[Sequence[bool]], z: float = Z_95) -> dict[str, float]:
    """The object-level success rate (the mean over objects of each object's rate over its
    trials) and its 95% interval: Wilson's at the effective sample size n / deff, deff = 1 +
    (mean trials per object - 1) x :func:`intraclass_correlation`."""
    groups = [list(g) for g in groups if len(g)]
    k, n = len(groups), sum(len(g) for g in groups)
    if k == 0:
        return {"object_rate": 0.0, "object_ci_low": 0.0, "object_ci_high": 1.0, "n_objects": 0, "icc": 1.0}
    rate = sum(sum(map(bool, g)) / len(g) for g in groups) / k
    rho = intraclass_correlation(groups)
    n_eff = n / (1.0 + (n / k - 1.0) * rho)
    low, high = _wilson_p(rate, n_eff, z)
    return {"object_rate": rate, "object_ci_low": low, "object_ci_high": high, "n_objects": k, "icc": rho}


def _wilson_p(p: float, n: float, z: float) -> tuple[float, float]:
    """Wilson's score interval of a proportion p at a (possibly fractional) sample size n."""
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    low = 0.0 if p <= 0 else max(0.0, centre - half)
    high = 1.0 if p >= 1 else min(1.0, centre + half)
    return low, high


def success_summary(
    success: Sequence[bool], motion_cm: Sequence[float], objects: Sequence[str] | None = None
) -> dict[str, float | None]:
    """success_rate, its 95% Wilson interval over trials, mean post-grasp motion of the
    successes (None when nothing was held: JSON has no NaN), n; with ``objects`` (each
    trial's object) also :func:`object_interval`'s figures over the objects."""
    n = len(success)
    k = int(sum(bool(s) for s in success))
    low, high = wilson_interval(k, n)
    held = [m for s, m in zip(success, motion_cm) if s]
    out: dict[str, float | None] = {
        "success_rate": k / n if n else 0.0,
        "ci_low": low,
        "ci_high": high,
        "post_grasp_motion_cm": float(sum(held) / len(held)) if held else None,
        "n": n,
    }
    if objects is not None:
        by_object: dict[str, list[bool]] = {}
        for o, s in zip(objects, success):
            by_object.setdefault(o, []).append(bool(s))
        out.update(object_interval(list(by_object.values())))
    return out


def success_count(summary: Mapping[str, Any]) -> int:
    """The number of successes in a success summary (``success_rate``, ``n``)."""
    return round(summary["success_rate"] * summary["n"])


def most_successes(evidence: Mapping[Any, Mapping[str, Any]], current: Any, margin: int = 1) -> Any:
    """The option whose success summary (``success_rate``, ``n``) has the most successes; a
    tie keeps ``current`` (else the first listed), and so does any gain below ``margin``
    successes (1: only a tie). How stages `tune` and `auto` choose on val."""
    if margin < 1:
        raise ValueError(f"margin must be at least 1, got {margin}")
    scores = {k: success_count(v) for k, v in evidence.items()}
    best = max(scores.values())
    if current in scores and best - scores[current] < margin:
        return current
    return next(k for k, v in scores.items() if v == best)
