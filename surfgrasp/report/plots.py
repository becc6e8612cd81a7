"""PNG plots of the report (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from surfgrasp import io


def _save(fig, path: Path) -> None:
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)


def success_vs_nocs_yaw(evaluate: Mapping[str, Any], nocs_yaws: list[int], path: Path) -> None:
    """Success rate of NOCS per yaw error, one line per row; ours as a dashed level."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, (row, per_method) in enumerate(evaluate.items()):
        color = f"C{i % 10}"
        rates = [
            100 * per_method[f"nocs-{y}"]["success_rate"] for y in nocs_yaws if f"nocs-{y}" in per_method
        ]
        ax.plot(nocs_yaws[: len(rates)], rates, "o-", color=color, label=row)
        if "ours" in per_method:
            ax.axhline(100 * per_method["ours"]["success_rate"], color=color, ls="--", lw=0.8)
    ax.set_xlabel("NOCS yaw error (deg)")
    ax.set_ylabel("success (%)")
    ax.set_ylim(-5, 105)
    ax.set_title("Grasp success vs NOCS yaw error (dashed: ours)")
    ax.legend(fontsize=7)
    _save(fig, path)


def precision_vs_yaw(precision: Mapping[str, Any], path: Path) -> None:
    """Median position error of every Table 2 method per yaw perturbation."""
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for method in precision.get("methods", ("ours", "naive")):
        per_yaw = precision.get(method, {})
        yaws = sorted(int(y) for y in per_yaw)
        ax.plot(yaws, [per_yaw[str(y)]["pos_err_median_cm"] for y in yaws], "o-", label=method)
    ax.set_xlabel("yaw perturbation (deg)")
    ax.set_ylabel("median position error (cm)")
    ax.set_title("Spatial precision on mug handles")
    ax.legend()
    _save(fig, path)


def time_vs_candidates(times: Mapping[str, float], path: Path) -> None:
    """Transfer wall time per object against the number of candidates."""
    counts = sorted(int(k) for k in times)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(counts, [times[str(k)] for k in counts], "o-")
    ax.set_xlabel("candidates")
    ax.set_ylabel("time per object (s)")
    ax.set_ylim(bottom=0)
    ax.set_title("Transfer time vs number of candidates")
    _save(fig, path)


def auto_calibration(auto: Mapping[str, Any], path: Path) -> None:
    """Each surface's calibrated chance to lift against its fit error (solid: feasible grasps,
    dashed: not feasible), over the val fits it was fitted on (dots at 1: lifted, 0: not;
    filled: feasible; spread vertically so that equal outcomes stay apart)."""
    import numpy as np

    fig, ax = plt.subplots(figsize=(6.5, 4))
    points = auto.get("val_points", {})
    errs = [pt[0] for pts in points.values() for pt in pts if pt[0] > 0]
    lo, hi = (min(errs) / 1.5, max(errs) * 1.5) if errs else (1e-3, 0.3)
    grid = np.geomspace(lo, hi, 200)
    for i, (surface, m) in enumerate(sorted(auto["calibration"].items())):
        color = f"C{i % 10}"
        for feasible, style in ((1, "-"), (0, "--")):
            z = m["a"] + m["b"] * np.log(grid) + m["c"] * feasible
            label = f"{surface} ({m['successes']}/{m['n']} lifted)" if feasible else None
            ax.plot(grid, 1.0 / (1.0 + np.exp(-z)), style, color=color, label=label)
        pts = np.asarray(points.get(surface, []), dtype=float).reshape(-1, 3)
        jitter = (np.arange(len(pts)) % 5 - 2) * 0.012 + (i - 1) * 0.03
        for feasible, face in ((1, color), (0, "none")):
            sel = pts[:, 2] == feasible
            ax.scatter(pts[sel, 0], pts[sel, 1] + jitter[sel], s=12, facecolors=face, edgecolors=color)
    ax.set_xscale("log")
    ax.set_xlabel("fit error (model units)")
    ax.set_ylabel("chance to lift")
    ax.set_ylim(-0.12, 1.12)
    ax.set_title("--surface auto, calibrated on val (solid/filled: feasible; dashed/open: not)", fontsize=9)
    ax.legend(fontsize=7)
    _save(fig, path)
