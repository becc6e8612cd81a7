"""The Markdown Table 1: our alignment scores beside the paper's."""

from __future__ import annotations

# Paper Table 1 (Chamfer x 1e-3, reconstructed vs perturbed), docs/method.md#evaluation.
PAPER_TABLE1 = {"mugs": (1.5, 17.5), "chairs": (5.8, 20.7), "planes": (7.8, 25.2), "cars": (0.8, 20.1)}


def _pm(mean: float | None, std: float | None) -> str:
    return "n/a" if mean is None else f"{mean:.2f} ± {std:.2f}"


def _num(value: float | None, digits: int) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def table1_markdown(metrics: dict[str, dict], shapes: int, repeats: int) -> str:
    """Markdown of Table 1 from metrics/align.json's per-category entries."""
    lines = [
        "# Table 1: whole-object shape alignment",
        "",
        "Two-way Chamfer distance x 1e-3 (sum of the mean squared nearest-neighbour distances both",
        "ways, unit-sphere units, on surface points of each mesh), mean ± std over repetitions of",
        (
            f"each repetition's mean over the non-anchor shapes; {shapes} shapes per category, "
            f"{repeats} repetitions."
        ),
        "Our categories are procedural stand-ins (surfgrasp/objects), not the paper's ShapeNet classes.",
        "",
        (
            "| source | category | reconstructed | perturbed | ratio | rotation err [deg] | tilt err "
            "[deg] | centre err |"
        ),
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, m in metrics.items():
        recon, perturbed = m["recon_chamfer_mean"], m["perturbed_chamfer_mean"]
        ratio = recon / perturbed if recon is not None and perturbed else None
        lines.append(
            f"| ours | {name} | {_pm(m['recon_chamfer_mean'], m['recon_chamfer_std'])} "
            f"| {_pm(m['perturbed_chamfer_mean'], m['perturbed_chamfer_std'])} | {_num(ratio, 2)} "
            f"| {_num(m['pose_rot_err_mean_deg'], 2)} | {_num(m['pose_tilt_err_mean_deg'], 2)} "
            f"| {_num(m['pose_trans_err_mean'], 3)} |"
        )
    for name, (recon, perturbed) in PAPER_TABLE1.items():
        lines.append(f"| paper | {name} | {recon} | {perturbed} | {recon / perturbed:.2f} | | | |")
    return "\n".join(lines) + "\n"
