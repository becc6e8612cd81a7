"""Success-rate statistics of lift trials."""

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


def success_summary(success: Sequence[bool], motion_cm: Sequence[float]) -> dict[str, float | None]:
    """success_rate, its 95% Wilson interval, mean post-grasp motion of the successes
    (None when nothing was held: JSON has no NaN), n."""
    n = len(success)
    k = int(sum(bool(s) for s in success))
    low, high = wilson_interval(k, n)
    held = [m for s, m in zip(success, motion_cm) if s]
    return {
        "success_rate": k / n if n else 0.0,
        "ci_low": low,
        "ci_high": high,
        "post_grasp_motion_cm": float(sum(held) / len(held)) if held else None,
        "n": n,
    }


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
