"""Stage `report`: the paper's three tables beside ours, plots, config and commit."""

from __future__ import annotations

import logging
import platform
from pathlib import Path

from surfgrasp import io
from surfgrasp.artifacts import REPORT_FILE, SURFACES, Workspace
from surfgrasp.report import paper, plots, tables
from surfgrasp.tracking.mlflow_run import git_commit

log = logging.getLogger(__name__)

PLOTS = ("success_vs_nocs_yaw.png", "precision_vs_yaw.png", "time_vs_candidates.png")


def _methods(evaluate: dict) -> list[str]:
    found = {m for per_method in evaluate.values() for m in per_method}
    nocs = sorted((m for m in found if m.startswith("nocs-")), key=lambda m: int(m.split("-")[1]))
    return [m for m in ("ours", "naive", "ndf", "ndf-cad") if m in found] + nocs


def ndf_training_line(ws: Workspace) -> str:
    """The NDF baseline's occupancy network in one sentence (metrics/train_ndf.json)."""
    m = io.read_json(ws.metrics_file("train_ndf"))
    return (f"NDF occupancy network (baseline, docs/ndf.md): {m['training_shapes']} training mugs "
            f"({m['extra_shapes']} extra procedural), {m['steps']} steps in {m['train_wall_s']:.0f} s; "
            f"occupancy IoU {m['val_iou']:.2f} (accuracy {m['val_accuracy']:.2f}) "
            f"on {m['val_shapes']} held-out mugs.")


def nocs_yaws(evaluate: dict) -> list[int]:
    return sorted({int(m.split("-")[1]) for per_method in evaluate.values() for m in per_method if m.startswith("nocs-")})


def build_report(ws: Workspace, out: Path, sim_thresholds: dict, experiment_note: str,
                 cloud_opening_surfaces: tuple[str, ...] = ("cylinder",)) -> dict:
    """Write report.md and the PNG plots into ``out``; returns a few headline figures.
    ``cloud_opening_surfaces``: ``transfer.opening.surfaces``, stated under Table 3."""
    align = io.read_json(ws.metrics_file("align"))
    precision = io.read_json(ws.metrics_file("precision"))
    # Rows only: the metrics file also holds the stage's wall time.
    evaluate = {row: m for row, m in io.read_json(ws.metrics_file("evaluate")).items() if isinstance(m, dict)}
    train = {s: io.read_json(ws.metrics_file(f"train_{s}")) for s in SURFACES}
    methods = _methods(evaluate)
    plots.success_vs_nocs_yaw(evaluate, nocs_yaws(evaluate), out / PLOTS[0])
    plots.precision_vs_yaw(precision, out / PLOTS[1])
    plots.time_vs_candidates(precision["time_s"], out / PLOTS[2])
    commit = git_commit(ws.root) or "unknown (not a git checkout)"
    text = "\n\n".join([
        "# surfgrasp report",
        f"Commit `{commit}`, {experiment_note}; Python {platform.python_version()} on {platform.machine()}. "
        "The resolved configuration is `params.yaml` of that commit.",
        "## Training (local-surface models)",
        tables.markdown_table(
            ["surface", "objects", "steps", "median grasp position error (cm)", "median orientation error (deg)", "final SDF L1"],
            [[s, m["objects"], m["steps"], m["grasp_pos_err_median_cm"], m["grasp_rot_err_median_deg"], f"{m['final_sdf_loss']:.4f}"]
             for s, m in train.items()]),
        ndf_training_line(ws),
        "## Table 1: shape alignment (two-way Chamfer x 1e-3)",
        tables.table1(align),
        "## Table 2: spatial precision on mug handles",
        "Normalised error: position and orientation errors divided by the table's maxima, averaged.",
        tables.table2(precision),
        f"Time per object: " + ", ".join(f"{k} candidates {v:.2f} s" for k, v in sorted(precision["time_s"].items(), key=lambda kv: int(kv[0]))) + " (paper: 4.62 s for 8 on a GPU).",
        tables.ndf_timing(precision),
        f"![precision]({PLOTS[1]})  ![time]({PLOTS[2]})",
        "## Table 3: grasp success % [95% Wilson interval] / post-grasp motion (cm)",
        "Success: after closing, lifting by {lift_height_m} m and holding {hold_s} s, the object rose by at least "
        "{success_lift_fraction:.0%} of the lift and both fingers are within {success_contact_dist_m} m of it. "
        "Post-grasp motion: the object's displacement between before the approach and after closing, "
        "averaged over the successful trials. Gripper opening: each method's own (the anchor's, scaled by the "
        "method's size estimate), except for {surfaces} grasps, which every method opens as wide as the cloud's "
        "material between the fingers needs.".format(surfaces=", ".join(cloud_opening_surfaces) or "no",
                                                      **sim_thresholds),
        tables.table3(evaluate, methods),
        paper.TABLE3_NOCS_NOTE,
        f"![success]({PLOTS[0]})",
    ]) + "\n"
    io.write_text(out / REPORT_FILE, text)
    ours = [m["ours"]["success_rate"] for m in evaluate.values() if "ours" in m]
    return {"rows": len(evaluate), "ours_success_min": min(ours) if ours else 0.0,
            "ours_success_mean": sum(ours) / len(ours) if ours else 0.0}
