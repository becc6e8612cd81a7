"""Markdown tables of the paper's three experiments, ours beside the paper's numbers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from surfgrasp.report import paper


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def table1(align: Mapping[str, Any]) -> str:
    """Alignment: reconstructed vs perturbed Chamfer (x 1e-3), ours per procedural category."""
    rows = []
    for category, m in sorted(align.items()):
        if not isinstance(m, Mapping) or "recon_chamfer_mean" not in m:
            continue
        rows.append([category, f"{m['recon_chamfer_mean']:.2f} ± {m['recon_chamfer_std']:.2f}",
                     f"{m['perturbed_chamfer_mean']:.2f} ± {m['perturbed_chamfer_std']:.2f}"])
    ours = markdown_table(["category (ours, procedural)", "reconstructed", "perturbed"], rows)
    theirs = markdown_table(["category (paper, ShapeNet)", "reconstructed", "perturbed"],
                            [[k, v[0], v[1]] for k, v in paper.TABLE1.items()])
    return ours + "\n\n" + theirs


def table2(precision: Mapping[str, Any]) -> str:
    """Spatial precision: normalised error (max 1) and median errors per yaw perturbation."""
    yaws = [str(y) for y in paper.TABLE2_YAWS]
    header = ["method"] + [f"{y}°" for y in yaws]
    rows = []
    for method in [m for m in ("ours", "naive", "ndf", "ndf-cad") if m in precision]:
        per_yaw = precision.get(method, {})
        rows.append([f"{method} (normalised)"] + [
            f"{per_yaw[y]['normalized_err_mean']:.2f} ± {per_yaw[y]['normalized_err_std']:.2f}" if y in per_yaw else "-"
            for y in yaws])
        rows.append([f"{method} (cm / deg)"] + [
            f"{per_yaw[y]['pos_err_median_cm']:.2f} / {per_yaw[y]['rot_err_median_deg']:.1f}" if y in per_yaw else "-"
            for y in yaws])
    for method, values in paper.TABLE2.items():
        rows.append([f"paper {method}" + (" (CAD points)" if method == "ndf" else "")] + list(values))
    rows.append(["paper ndf success %"] + list(paper.TABLE2_SUCCESS_NDF))
    return markdown_table(header, rows)


def ndf_timing(precision: Mapping[str, Any]) -> str:
    """One sentence: NDF's time per transfer (scan, CAD) beside the paper's."""
    t = precision.get("ndf_time_s")
    if not t:
        return "NDF: not run (no trained model in artifacts/models/ndf)."
    parts = [f"{m} {v['per_transfer_mean']:.2f} s" for m, v in t.items()]
    any_v = next(iter(t.values()))
    return (f"NDF time per transfer ({any_v['starts']} starts x {any_v['steps']} steps in one batch): "
            + ", ".join(parts) + f" (paper: {paper.TABLE2_TIME_S['ndf']} s for 8 poses, ours "
            f"{paper.TABLE2_TIME_S['ours']} s). `ndf` runs on the wrist-camera scan, `ndf-cad` on points "
            "sampled from the mesh at the true pose, as the paper ran NDF.")


def table3(evaluate: Mapping[str, Any], methods: list[str]) -> str:
    """Grasp success (% with 95% Wilson interval) / post-grasp motion (cm) per row and method."""
    header = ["row", "n"] + methods + ["paper ours"]
    rows = []
    for row, per_method in evaluate.items():
        if not isinstance(per_method, Mapping):
            continue
        n = next((m["n"] for m in per_method.values() if isinstance(m, Mapping) and "n" in m), 0)
        cells = []
        for method in methods:
            m = per_method.get(method)
            cells.append("-" if m is None else
                         f"{100 * m['success_rate']:.0f} [{100 * m['ci_low']:.0f}, {100 * m['ci_high']:.0f}] / "
                         f"{_fmt(m['post_grasp_motion_cm'])}")
        ref = paper.TABLE3_OURS.get(row)
        rows.append([row, n] + cells + [f"{ref[0]} / {ref[1]} (n={ref[2]})" if ref else "-"])
    return markdown_table(header, rows)
