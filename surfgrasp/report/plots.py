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
