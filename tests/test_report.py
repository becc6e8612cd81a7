"""Stage `report` on small hand-made metrics: tables with the paper's numbers, PNG plots."""

from surfgrasp import io
from surfgrasp.artifacts import Workspace
from surfgrasp.pipeline.report import PLOTS, build_report

SIM = {"lift_height_m": 0.2, "hold_s": 0.5, "success_lift_fraction": 0.8, "success_contact_dist_m": 0.002}


def cell(rate, motion, n=4):
    return {"success_rate": rate, "ci_low": 0.1, "ci_high": 1.0, "post_grasp_motion_cm": motion, "n": n}


def write_metrics(ws: Workspace) -> None:
    io.write_json(ws.metrics_file("align"), {"mug": {"recon_chamfer_mean": 3.0, "recon_chamfer_std": 0.1,
                                                     "perturbed_chamfer_mean": 21.5, "perturbed_chamfer_std": 1.0}})
    per_yaw = {str(y): {"pos_err_median_cm": 0.3, "rot_err_median_deg": 3.0, "normalized_err_mean": 0.1,
                        "normalized_err_std": 0.05} for y in (0, 10, 20, 30, 40)}
    io.write_json(ws.metrics_file("precision"), {"ours": per_yaw, "naive": per_yaw, "time_s": {"8": 1.1, "12": 1.2}})
    io.write_json(ws.metrics_file("evaluate"), {
        "mugs-handle": {"ours": cell(1.0, 0.2), "naive": cell(0.25, 0.5), "nocs-0": cell(1.0, 0.2),
                        "nocs-20": cell(0.5, 0.3), "nocs-40": cell(0.0, None)}, "wall_s": 12.0})
    for s in ("handle", "rim", "cylinder"):
        io.write_json(ws.metrics_file(f"train_{s}"), {"objects": 12, "steps": 2000, "grasp_pos_err_median_cm": 0.1,
                                                      "grasp_rot_err_median_deg": 1.0, "final_sdf_loss": 0.003})
    io.write_json(ws.metrics_file("train_ndf"), {"training_shapes": 24, "extra_shapes": 12, "steps": 800,
                                                 "train_wall_s": 200.0, "val_iou": 0.61, "val_accuracy": 0.8,
                                                 "val_shapes": 4})


def test_report_has_the_three_tables_with_paper_numbers_and_plots(tmp_path):
    ws = Workspace(tmp_path)
    write_metrics(ws)
    out = tmp_path / "report"
    summary = build_report(ws, out, SIM, "experiment test")
    text = (out / "report.md").read_text()
    for heading in ("Table 1", "Table 2", "Table 3"):
        assert heading in text
    assert "17.5" in text and "0.47" in text and "100 / 0.2 (n=16)" in text  # the paper's numbers
    assert "100 [10, 100] / 0.20" in text  # ours, mugs-handle
    assert "nocs-40" in text and "| - |" not in text.split("Table 3")[1].split("\n")[3]
    for name in PLOTS:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summary["ours_success_min"] == 1.0
    assert "except for cylinder grasps" in text  # the opening rule of the evaluation
    assert "IoU 0.61" in text and "paper ndf (CAD points) | 0.29" in text  # the NDF baseline
    assert "NDF: not run" in text  # this precision file has no ndf timings
    build_report(ws, out, SIM, "experiment test", ("handle", "cylinder"))
    assert "except for handle, cylinder grasps" in (out / "report.md").read_text()
