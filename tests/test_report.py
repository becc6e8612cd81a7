"""Stage `report` on small hand-made metrics: tables with the paper's numbers, PNG plots."""

from surfgrasp import io
from surfgrasp.artifacts import Workspace, write_grasps, write_trials
from surfgrasp.pipeline.report import PLOTS, build_report
from surfgrasp.report.tables import failure_table

SIM = {"lift_height_m": 0.2, "hold_s": 0.5, "success_lift_fraction": 0.8, "success_contact_dist_m": 0.002}


def cell(rate, motion, n=4):
    return {"success_rate": rate, "ci_low": 0.1, "ci_high": 1.0, "post_grasp_motion_cm": motion, "n": n}


SEEDS = {"seed": 0, "test_seed": 1000, "scan_seed": 0, "scan_yaws": 3}


def grasp(row, obj, yaw, fit_error, accepted=True, method="ours"):
    """A record of artifacts/transfer/grasps.json, with the fields the report reads."""
    return {
        "row": row,
        "object": obj,
        "yaw_index": yaw,
        "method": method,
        "fit_error": fit_error,
        "accepted": accepted,
    }


def trial(row, obj, yaw, success, failure="", method="ours"):
    """A record of artifacts/evaluate/trials.json, with the fields the report reads."""
    return {
        "row": row,
        "object": obj,
        "yaw_index": yaw,
        "method": method,
        "success": success,
        "failure": failure,
    }


def write_metrics(ws: Workspace, cloud_surfaces=("cylinder",)) -> None:
    cloud_surfaces = list(cloud_surfaces)
    io.write_json(
        ws.metrics_file("align"),
        {
            "mug": {
                "recon_chamfer_mean": 3.0,
                "recon_chamfer_std": 0.1,
                "perturbed_chamfer_mean": 21.5,
                "perturbed_chamfer_std": 1.0,
            }
        },
    )
    per_yaw = {
        str(y): {
            "pos_err_median_cm": 0.3,
            "rot_err_median_deg": 3.0,
            "normalized_err_mean": 0.1,
            "normalized_err_std": 0.05,
        }
        for y in (0, 10, 20, 30, 40)
    }
    io.write_json(
        ws.metrics_file("precision"), {"ours": per_yaw, "naive": per_yaw, "time_s": {"8": 1.1, "12": 1.2}}
    )
    io.write_json(
        ws.metrics_file("evaluate"),
        {
            "mugs-handle": {
                "ours": cell(1.0, 0.2),
                "naive": cell(0.25, 0.5),
                "nocs-0": cell(1.0, 0.2),
                "nocs-20": cell(0.5, 0.3),
                "nocs-40": cell(0.0, None),
                "ours-yaw0": cell(1.0, 0.2, 2),
                "ours-ring": cell(0.5, 0.4, 2),
                "candidates-only": cell(0.0, None, 2),
            },
            "wall_s": 12.0,
        },
    )
    io.write_json(
        ws.metrics_file("prepare"),
        {"objects_per_split": {"train": {"mug": 12}, "val": {"mug": 6}, "test": {"mug": 16}}},
    )
    io.write_json(
        ws.metrics_file("tune"),
        {
            "objects": {"mugs-handle": 6},
            "yaws": 3,
            "min_gain": 2,
            "settings_tried": 5,
            "chosen": {
                "patterns": {"mugs-handle": "ring"},
                "surfaces": {"handle": {"sphere_radius": 0.5, "prune_keep": 4}},
                "max_fit_error": {"handle": 0.05, "rim": 0.1},
                "cloud_opening_surfaces": cloud_surfaces,
                "select": {"handle": "best", "rim": "feasible"},
            },
        },
    )

    def auto_cell(k: int, n: int) -> dict:
        return {"success_rate": k / n, "ci_low": 0.1, "ci_high": 0.9, "post_grasp_motion_cm": 0.3, "n": n}

    rules = ("calibrated_feasible", "calibrated", "raw_feasible", "raw")
    io.write_json(
        ws.metrics_file("auto"),
        {
            "rule": "calibrated_feasible",
            "configured_rule": "calibrated_feasible",
            "surfaces": ["cylinder", "handle"],
            "calibration": {
                "cylinder": {"a": -5.0, "b": -1.5, "c": 1.0, "n": 10, "successes": 4},
                "handle": {"a": -6.0, "b": -2.0, "c": 3.0, "n": 10, "successes": 3},
            },
            "val_points": {"cylinder": [[0.01, 1, 1], [0.08, 0, 0]], "handle": [[0.02, 0, 1]]},
            **{
                split: {
                    "objects": 10,
                    "rules": {r: auto_cell(k, 10) for r, k in zip(rules, (9, 8, 7, 5))},
                    "oracle": auto_cell(10, 10),
                    "feasibility": {
                        "working": 7,
                        "working_not_feasible": 1,
                        "failing": 13,
                        "failing_not_feasible": 9,
                    },
                    "families": {
                        "box": {**auto_cell(4, 5), "picked": {"cylinder": 4, "handle": 1}, "oracle": 1.0},
                    },
                }
                for split in ("val", "test")
            },
        },
    )
    # ours' 4 mugs-handle trials of metrics/evaluate.json, all lifted
    write_grasps(ws, [grasp("mugs-handle", f"mug_test_{i:03d}", 0, 0.01 + 0.002 * i) for i in range(4)])
    write_trials(ws, [trial("mugs-handle", f"mug_test_{i:03d}", 0, True) for i in range(4)])
    for s in ("handle", "rim", "cylinder"):
        io.write_json(
            ws.metrics_file(f"train_{s}"),
            {
                "objects": 12,
                "steps": 2000,
                "grasp_pos_err_median_cm": 0.1,
                "grasp_rot_err_median_deg": 1.0,
                "final_sdf_loss": 0.003,
            },
        )
    io.write_json(
        ws.metrics_file("train_ndf"),
        {
            "training_shapes": 24,
            "extra_shapes": 12,
            "steps": 800,
            "train_wall_s": 200.0,
            "val_iou": 0.61,
            "val_accuracy": 0.8,
            "val_shapes": 4,
        },
    )


def test_report_has_the_three_tables_with_paper_numbers_and_plots(tmp_path):
    ws = Workspace(tmp_path)
    write_metrics(ws)
    out = tmp_path / "report"
    summary = build_report(ws, out, SIM, "experiment test", SEEDS)
    text = (out / "report.md").read_text()
    for heading in ("Table 1", "Table 2", "Table 3", "Ablations", "Data splits"):
        assert heading in text
    assert "17.5" in text and "0.47" in text  # the paper's numbers
    # the paper's full Table 3, its NOCS mug-handle row quoted as METHOD.md has it
    assert "| mugs-handle | 16 | 100 / 0.20 | 100 / 0.58 | 100 / 0.70 | 12 / 1.66 | 0 / - | 0 / - |" in text
    assert "100 [10, 100] / 0.20" in text  # ours, mugs-handle
    table3 = text.split("## Table 3")[1].split("\n\n")[3]
    assert "nocs-40" in table3 and "ours-ring" not in table3  # ablations have their own table
    assert "| mugs-handle | 4 |" in table3  # n = trials
    assert "mugs-handle nocs-20: 50% (n=4) below the paper's 100%" in text
    assert "mugs-handle nocs-40: 0% (n=4) below the paper's 12% (within our 95% interval)" in text
    ablations = text.split("## Ablations")[1]
    assert "| mugs-handle | 2 | 100 [10, 100] / 0.20 | 50 [10, 100] / 0.40 | 0 [10, 100] / - |" in ablations
    assert (
        "Tuned on val" in text and "mugs-handle ring" in text and "max_fit_error handle 0.05, rim 0.1" in text
    )
    assert "passes the feasibility checks (transfer.select feasible) on: rim; max_fit_error" in text
    assert (
        "max_fit_error handle 0.05, rim 0.1. A step moved off the value in force only on at least 2 more"
        in text
    )
    assert "test objects from their own stream, seed 1000" in text and "val: mug 6" in text
    auto = text.split("## Choosing the surface")[1].split("## Ablations")[0]
    assert "rule in force `calibrated_feasible`, the configured rule" in auto
    assert "handle 3/10 lifted, b -2.00, c 3.00" in auto
    assert (
        "| `raw`: lowest raw fit error (the previous `--surface auto`) | 50 [10, 90] (10) | "
        "50 [10, 90] (10) |" in auto
    )
    assert "| box | 5 | 80 | 100 | cylinder 4, handle 1 |" in auto
    assert "val: 1 of 7 grasps that lift and 9 of 13 that do not were judged not feasible" in auto
    for name in PLOTS:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summary["ours_success_min"] == 1.0
    assert "except for cylinder grasps" in text  # the opening rule of the evaluation
    assert "IoU 0.61" in text  # the NDF baseline's training line
    assert "paper ndf (CAD points)" in text and "0.29 ± 0.2 / 100" in text  # the paper's NDF column
    assert "NDF: not run" in text  # this precision file has no ndf timings
    fails = text.split("### Where ours fails")[1].split("## Choosing the surface")[0]
    assert "| mugs-handle | 4 | 0 | - | 0.013 | - |" in fails  # median of 0.010..0.016
    write_metrics(ws, ("handle", "cylinder"))  # the opening rule chosen on val
    build_report(ws, out, SIM, "experiment test", SEEDS)
    assert "except for handle, cylinder grasps" in (out / "report.md").read_text()


def test_ndf_timing_line_quotes_both_methods_and_the_paper():
    from surfgrasp.report.tables import ndf_timing

    t = {
        m: {"per_transfer_mean": v, "per_transfer_max": v, "transfers": 2, "starts": 8, "steps": 50}
        for m, v in (("ndf", 3.25), ("ndf-cad", 2.5))
    }
    line = ndf_timing({"ndf_time_s": t})
    assert "8 starts x 50 steps" in line and "ndf 3.25 s" in line and "ndf-cad 2.50 s" in line
    assert "62.2 s for 8 poses" in line


def test_rows_not_in_the_paper_show_dashes_in_its_columns_and_say_why(tmp_path):
    """cups-handle and pitchers-handle (sizes below and above the mugs') are ours only:
    the paper's Table 3 lists them with a dash in every column and a note on why they exist."""
    ws = Workspace(tmp_path)
    write_metrics(ws)
    evaluate = io.read_json(ws.metrics_file("evaluate"))
    evaluate["cups-handle"] = {"ours": cell(0.5, 0.3), "nocs-0": cell(1.0, 0.2)}
    evaluate["pitchers-handle"] = {"ours": cell(0.25, 0.4), "nocs-0": cell(0.0, None)}
    io.write_json(ws.metrics_file("evaluate"), evaluate)
    out = tmp_path / "report"
    build_report(ws, out, SIM, "experiment test", SEEDS)
    text = (out / "report.md").read_text()
    section = text.split("## Table 3")[1].split("## Choosing the surface")[0]
    ours, paper_part = section.split("The paper's Table 3")
    assert "| cups-handle | 4 |" in ours and "| pitchers-handle | 4 |" in ours
    dashes = " | ".join(["—"] * 7)
    assert f"| cups-handle | {dashes} |" in paper_part and f"| pitchers-handle | {dashes} |" in paper_part
    assert "| mugs-handle | 16 | 100 / 0.20 |" in paper_part  # the paper's rows as before
    assert "- cups-handle: not in the paper: sizes below the mugs'" in paper_part
    assert "- pitchers-handle: not in the paper: sizes above the mugs'" in paper_part
    below = section.split("Below the paper:")[1].split("### The lift test")[0]
    assert "cups-handle" not in below and "pitchers-handle" not in below  # nothing to compare with


def test_every_configured_row_is_in_the_paper_or_says_why_not(root):
    from surfgrasp.config.compose import load_params
    from surfgrasp.report import paper
    from surfgrasp.report.tables import NOT_IN_PAPER, not_in_paper, table3_paper

    rows = list(load_params(root / "params.yaml").transfer.rows)
    assert {"cups-handle", "pitchers-handle"} <= set(not_in_paper(rows))
    assert set(not_in_paper(rows)) <= set(NOT_IN_PAPER)
    assert set(paper.TABLE3) <= set(rows)
    assert table3_paper() == table3_paper(list(paper.TABLE3))  # only the paper's rows: no note
    assert "not in the paper" not in table3_paper()


def test_below_the_paper_shows_a_decimal_where_the_rounded_rate_equals_the_paper():
    """60/66 = 90.9% is below the paper's 91% for headphones-rim: the line says 90.9, not 91."""
    from surfgrasp.report.tables import below_paper

    def rate(k, n, lo, hi):
        return {"success_rate": k / n, "ci_low": lo, "ci_high": hi, "n": n, "post_grasp_motion_cm": 0.2}

    lines = below_paper(
        {"headphones-rim": {"ours": rate(60, 66, 0.82, 0.96)}, "mugs-rim": {"ours": rate(3, 4, 0.3, 0.95)}}
    )
    assert lines == [
        "- headphones-rim ours: 90.9% (n=66) below the paper's 91% (within our 95% interval)",
        "- mugs-rim ours: 75% (n=4) below the paper's 100% (outside our 95% interval)",
    ]


def test_failure_table_counts_ours_failures_by_cause_with_the_fit_errors_apart():
    """Known answer: 2 lifts (fit errors 0.01, 0.02), 2 closed on air (0.03, 0.05), 1 rejected
    fit (no grasp, so no fit error in the failed median); other methods are left out."""
    g = [
        grasp("cups-handle", "a", 0, 0.01),
        grasp("cups-handle", "a", 1, 0.03),
        grasp("cups-handle", "b", 0, 0.02),
        grasp("cups-handle", "b", 1, 0.05),
        grasp("cups-handle", "c", 0, 0.09, accepted=False),
        grasp("cups-handle", "a", 0, 0.5, method="naive"),
    ]
    t = [
        trial("cups-handle", "a", 0, True),
        trial("cups-handle", "a", 1, False, "closed_on_air"),
        trial("cups-handle", "b", 0, True),
        trial("cups-handle", "b", 1, False, "closed_on_air"),
        trial("cups-handle", "c", 0, False, "no_grasp"),
        trial("cups-handle", "a", 0, False, "dropped", method="naive"),
        trial("mugs-rim", "m", 0, True),
    ]
    lines = failure_table(t, g).splitlines()
    assert lines[0] == (
        "| row | trials | failed | failures by cause | fit error: lifted | fit error: failed |"
    )
    assert lines[2] == "| cups-handle | 5 | 3 | closed_on_air 2, no_grasp 1 | 0.015 | 0.040 |"
    assert lines[3] == "| mugs-rim | 1 | 0 | - | - | - |"  # a trial without its grasp record
    assert len(lines) == 4


def test_auto_table_scores_each_group_apart_with_its_picks(tmp_path):
    from surfgrasp.pipeline.report import auto_text
    from surfgrasp.report.tables import auto_table

    ws = Workspace(tmp_path)
    write_metrics(ws)
    auto = io.read_json(ws.metrics_file("auto"))
    assert "group" not in auto_table(auto) and "Group" not in auto_text(auto)  # none configured
    real = {
        **auto["test"],
        "objects": 3,
        "rules": {r: {**m, "n": 3} for r, m in auto["test"]["rules"].items()},
        "families": {"box": {**auto["test"]["families"]["box"], "n": 2, "picked": {"cylinder": 2}}},
    }
    auto["groups"] = {"real": real}
    table = auto_table(auto)
    assert table.splitlines()[0] == "| rule | val (n) | test (n) | group real (n) |"
    assert (
        "| `raw`: lowest raw fit error (the previous `--surface auto`) | 50 [10, 90] (10) | "
        "50 [10, 90] (10) | 50 [10, 90] (3) |" in table
    )
    picks = table.split("Objects of group `real` per family")[1]
    assert "| box | 2 | 80 | 100 | cylinder 2 |" in picks
    assert "group real: 1 of 7 grasps that lift" in table
    assert "Group `real` (3 objects, `auto.groups`)" in auto_text(auto)


def test_the_real_rows_say_whether_tune_saw_their_val_objects():
    from surfgrasp.pipeline.report import expert_rows_text

    evaluate = {
        "mugs-handle": {"ours": {}},
        "real-rim": {"ours": {}, "expert": {}},
        "real-handle": {"expert": {}},
    }
    assert expert_rows_text({"mugs-handle": {"ours": {}}}, {}) == ""  # no expert rows, no text
    text = expert_rows_text(evaluate, {"rows": {"real-rim": {}}, "objects": {"real-rim": 6}})
    assert text.startswith("Rows real-rim, real-handle: meshes no one on this project made")
    assert "Their val objects (real-rim: 6) join stage tune's evidence" in text
    assert "no val objects" not in text
    assert "They have no val objects: nothing is chosen on them." in expert_rows_text(evaluate, {"rows": {}})


def test_lift_test_table_and_where_ours_loses():
    from surfgrasp.report.tables import lift_test_table, where_ours_loses

    def c(rate, n=10, low=None, high=None, **extra):
        return {
            "success_rate": rate,
            "ci_low": rate - 0.1 if low is None else low,
            "ci_high": min(1.0, rate + 0.1) if high is None else high,
            "n": n,
            "post_grasp_motion_cm": 0.1,
            **extra,
        }

    evaluate = {
        "mugs-handle": {
            "ours": c(0.6, lift_rate=0.9, on_part_rate=0.7, lenient=c(0.9, low=0.6, high=0.98)),
            "naive": c(0.9, low=0.75, high=0.97),
            "expert": c(1.0),
        },
        "bottles-cylinder": {"ours": c(0.97), "nocs-0": c(0.5)},
    }
    table = lift_test_table(evaluate)
    assert "| mugs-handle | 10 | 60 [50, 70] · lift 90 · part 70 · lenient 90 [60, 98] |" in table
    trials = [
        {"row": "mugs-handle", "method": "ours", "success": False, "failure": f}
        for f in ("off_part", "off_part", "swung")
    ]
    lines = where_ours_loses(evaluate, trials)
    naive = [ln for ln in lines if "naive" in ln]
    assert len(naive) == 1 and "above ours 60%" in naive[0] and "do not overlap" in naive[0]
    assert "ours' failures: off_part 2, swung 1" in naive[0]
    assert not any("expert" in ln or "bottles" in ln for ln in lines)  # the expert is no baseline
    below = [ln for ln in lines if "below the paper" in ln]
    assert below and below[0].startswith("- mugs-handle ours: 60%")
    precision = {"ours": {"0": {"normalized_err_mean": 0.3}}, "naive": {"0": {"normalized_err_mean": 0.1}}}
    assert any("Table 2 at 0 deg: naive" in ln for ln in where_ours_loses(evaluate, trials, precision))


ROWS_13 = (
    "bags-handle",
    "bottles-cylinder",
    "bowls-rim",
    "boxes-cylinder",
    "cans-cylinder",
    "cups-handle",
    "headphones-rim",
    "mugs-handle",
    "mugs-rim",
    "pitchers-handle",
    "real-cylinder",
    "real-handle",
    "real-rim",
)


def thirteen_rows() -> dict:
    """Table 3 of 13 rows as metrics/evaluate.json has them: ours, naive and NOCS at five yaw
    errors everywhere (object-level intervals on ours), NDF on the mug rows, the expert on the
    real ones."""

    def c(rate, objects=False):
        m = {**cell(rate, 0.3, n=12), "ci_low": max(rate - 0.2, 0.0), "ci_high": min(rate + 0.1, 1.0)}
        if objects:
            m.update(object_ci_low=max(rate - 0.3, 0.0), object_ci_high=1.0, object_rate=rate, n_objects=4)
        return m

    evaluate = {}
    for k, row in enumerate(ROWS_13):
        methods = {"ours": c(0.9 - 0.02 * k, objects=True), "naive": c(0.1 + 0.05 * k)}
        methods |= {f"nocs-{y}": c(max(1.0 - y / 80 - 0.03 * k, 0.0)) for y in (0, 20, 40, 60, 80)}
        if row.startswith("mugs-"):
            methods |= {"ndf": c(0.2), "ndf-cad": c(0.7)}
        if row.startswith("real-"):
            methods["expert"] = c(1.0)
        evaluate[row] = methods
    return evaluate


def precision_with_quartiles() -> dict:
    per_method = {}
    for i, m in enumerate(("ours", "ours-ring", "naive", "ndf", "ndf-cad")):
        per_method[m] = {
            str(y): {
                "pos_err_median_cm": 0.5 + 0.1 * i + 0.01 * y,
                "pos_err_quartiles_cm": [0.4 + 0.1 * i, 0.7 + 0.1 * i + 0.02 * y],
                "rot_err_median_deg": 5.0 + i + 0.2 * y,
                "rot_err_quartiles_deg": [4.0 + i, 8.0 + i + 0.3 * y],
                "normalized_err_mean": 0.15 + 0.02 * i + 0.005 * y,
                "normalized_err_std": 0.05,
            }
            for y in (0, 10, 20, 30, 40)
        }
    return {"methods": list(per_method), **per_method, "time_s": {"8": 1.1, "12": 1.2}}


def report_figures(tmp_path, evaluate=None, precision=None) -> dict:
    """Every figure of the report drawn (and written) from the given metrics."""
    from surfgrasp.pipeline.report import nocs_yaws
    from surfgrasp.report import plots

    evaluate = thirteen_rows() if evaluate is None else evaluate
    precision = precision_with_quartiles() if precision is None else precision
    return {
        "table3_success": plots.table3_success(evaluate, tmp_path / "t3.png"),
        "success_vs_nocs_yaw": plots.success_vs_nocs_yaw(evaluate, nocs_yaws(evaluate), tmp_path / "n.png"),
        "precision_vs_yaw": plots.precision_vs_yaw(precision, tmp_path / "p.png"),
        "time_vs_candidates": plots.time_vs_candidates(precision["time_s"], tmp_path / "t.png"),
    }


def test_every_method_has_one_colour_the_same_in_every_figure(tmp_path, monkeypatch):
    from surfgrasp.report import plots

    methods = ["ours", "naive", "ndf", "ndf-cad", "expert"]
    methods += ["ours-yaw0", "ours-ring", "candidates-only", "ours-ideal-sensing", "ours-full"]
    nocs = [f"nocs-{y}" for y in (0, 20, 40, 60, 80)]
    colours = [plots.method_color(m) for m in methods + nocs]
    assert len(set(colours)) == len(colours)  # no two methods share a colour
    assert plots.PAPER_COLOR not in colours  # black is the paper's
    assert plots.method_color("ours") == plots.method_color("ours")  # a function of the name only
    assert plots.method_color("something-new") in plots.GREYS
    # NOCS' yaw errors on a scale of their own: none of them is a method's palette colour
    assert not set(colours[-5:]) & set(plots.METHOD_COLORS.values())

    def method_colours(figures) -> dict[str, set[str]]:
        seen: dict[str, set[str]] = {}
        for name, fig in figures.items():
            if name == "success_vs_nocs_yaw":  # colour per row there: every line is NOCS
                continue
            for panel in plots.figure_colors(fig):
                for gid, cs in panel.items():
                    if gid != "paper":
                        seen.setdefault(gid, set()).update(cs)
        return seen

    seen = method_colours(report_figures(tmp_path))
    assert {"ours", "naive", "nocs-0", "ndf", "ndf-cad", "expert", "ours-ring"} <= set(seen)
    for method, cs in seen.items():
        assert cs == {plots.method_color(method).lower()}, method
    # every figure takes ours' colour from the palette: change it and all of them follow
    monkeypatch.setitem(plots.METHOD_COLORS, "ours", "#123456")
    figures = report_figures(tmp_path)
    assert method_colours(figures)["ours"] == {"#123456"}
    for name in ("table3_success", "precision_vs_yaw", "time_vs_candidates"):
        assert any("ours" in panel for panel in plots.figure_colors(figures[name])), name


def test_no_colour_repeats_within_a_panel_of_thirteen_rows(tmp_path):
    from surfgrasp.report import plots

    figures = report_figures(tmp_path)
    for name in ("table3_success", "success_vs_nocs_yaw"):
        panels = [p for p in plots.figure_colors(figures[name]) if p]
        assert len(panels) == 3, name  # handle, rim, cylinder
        for panel in panels:
            drawn = {gid: cs for gid, cs in panel.items() if gid != "paper"}
            assert all(len(cs) == 1 for cs in drawn.values()), (name, drawn)
            flat = [next(iter(cs)) for cs in drawn.values()]
            assert len(set(flat)) == len(flat), (name, drawn)
            assert plots.PAPER_COLOR not in flat or name == "success_vs_nocs_yaw"
    nocs = plots.figure_colors(figures["success_vs_nocs_yaw"])
    assert [sorted(p) for p in nocs if p] == [
        ["bags-handle", "cups-handle", "mugs-handle", "pitchers-handle", "real-handle"],
        ["bowls-rim", "headphones-rim", "mugs-rim", "real-rim"],
        ["bottles-cylinder", "boxes-cylinder", "cans-cylinder", "real-cylinder"],
    ]
    t3 = [p for p in plots.figure_colors(figures["table3_success"]) if p]
    assert set(t3[0]) == {"ours", "naive", "nocs-0", "ndf", "ndf-cad", "expert", "paper"}
    assert set(t3[2]) == {"ours", "naive", "nocs-0", "expert", "paper"}  # no NDF on cylinders


def test_table3_figure_uses_the_object_interval_and_marks_the_papers_rows(tmp_path):
    from surfgrasp.report import paper

    evaluate = thirteen_rows()
    fig = report_figures(tmp_path, evaluate)["table3_success"]
    lines = [ln for ax in fig.axes for ln in ax.lines]
    marks = {ln.get_label(): ln for ln in lines if ln.get_gid() == "paper"}
    expected = {f"paper {r} {m}" for r in paper.TABLE3 for m in ("ours", "nocs-0")}
    assert set(marks) == expected  # and none for rows the paper has not (cups, pitchers, boxes, real)
    for row, p in paper.TABLE3.items():
        assert list(marks[f"paper {row} ours"].get_ydata()) == [p["ours"][0]]
        assert list(marks[f"paper {row} nocs-0"].get_ydata()) == [p["nocs"][0][0]]
        assert marks[f"paper {row} ours"].get_marker() == "D"
        assert marks[f"paper {row} ours"].get_markerfacecolor() == "none"
    # ours' error bar spans the interval over objects, not Wilson's over trials
    handle = fig.axes[0]
    rows = [t.get_text() for t in handle.get_xticklabels()]
    bars = [c for c in handle.collections if c.get_gid() == "ours"]
    segments = bars[0].get_segments()
    i = rows.index("mugs")
    ours = evaluate["mugs-handle"]["ours"]
    assert segments[i][:, 1].tolist() == [100 * ours["object_ci_low"], 100 * ours["object_ci_high"]]


def test_nocs_and_precision_figures_draw_the_papers_curves(tmp_path):
    from surfgrasp.report import paper, plots

    figures = report_figures(tmp_path)
    curves = {
        ln.get_label(): ln for ax in figures["success_vs_nocs_yaw"].axes for ln in ax.lines if ln.get_gid()
    }
    for row in ROWS_13:
        assert (f"paper {row}" in curves) == (row in paper.TABLE3), row
        assert row in curves  # the NOCS line of every row
    mugs = curves["paper mugs-handle"]
    assert list(mugs.get_ydata()) == [v[0] for v in paper.TABLE3["mugs-handle"]["nocs"]]
    assert mugs.get_linestyle() == "--" and mugs.get_color() == curves["mugs-handle"].get_color()
    bands = [p for ax in figures["success_vs_nocs_yaw"].axes for p in ax.patches if p.get_gid()]
    assert len(bands) == len(ROWS_13)  # ours' interval per row
    fig = figures["precision_vs_yaw"]
    assert len(fig.axes) == 3
    paper_lines = {ln.get_label(): ln for ln in fig.axes[2].lines if ln.get_label().startswith("paper")}
    assert set(paper_lines) == {"paper ours", "paper ndf", "paper naive"}
    assert paper_lines["paper ndf"].get_color() == plots.method_color("ndf-cad")  # CAD points, as ours
    assert list(paper_lines["paper ours"].get_ydata()) == [v[0] for v in paper.TABLE2["ours"]]
    for ax in fig.axes[:2]:  # the quartile bands, one per method
        assert sorted(c.get_gid() for c in ax.collections) == sorted(precision_with_quartiles()["methods"])
    # an older precision file without quartiles (nor a methods list): lines only
    old = report_figures(
        tmp_path,
        precision={
            "ours": {"0": {"pos_err_median_cm": 0.3, "rot_err_median_deg": 3.0, "normalized_err_mean": 0.1}},
            "time_s": {"8": 1.0},
        },
    )
    assert not old["precision_vs_yaw"].axes[0].collections and old["precision_vs_yaw"].axes[0].lines


def test_report_writes_every_figure_as_png_and_dvc_declares_them(tmp_path, root):
    import yaml

    ws = Workspace(tmp_path)
    write_metrics(ws)
    io.write_json(ws.metrics_file("evaluate"), {**thirteen_rows(), "wall_s": 1.0})
    io.write_json(ws.metrics_file("precision"), precision_with_quartiles())
    out = tmp_path / "report"
    build_report(ws, out, SIM, "experiment test", SEEDS)
    assert "table3_success.png" in PLOTS
    for name in PLOTS:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    report = yaml.safe_load((root / "dvc.yaml").read_text())["stages"]["report"]
    declared = {next(iter(p)): p[next(iter(p))] for p in report["plots"]}
    for name in PLOTS:
        assert declared[f"artifacts/report/{name}"] == {"cache": False}, name
