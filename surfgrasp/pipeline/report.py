"""Stage `report`: the paper's three tables beside ours, plots, config and commit."""

from __future__ import annotations

import logging
import platform
from pathlib import Path

from surfgrasp import io
from surfgrasp.artifacts import REPORT_FILE, SURFACES, Workspace, read_grasps
from surfgrasp.report import paper, plots, tables
from surfgrasp.tracking.mlflow_run import git_commit

log = logging.getLogger(__name__)

PLOTS = (
    "success_vs_nocs_yaw.png",
    "precision_vs_yaw.png",
    "time_vs_candidates.png",
    "auto_calibration.png",
    "table3_success.png",
)


LIFT_TEST_TEXT = (
    "Each cell: success % [95% interval] under the default lift test; `lift`, the trials "
    "lifted and carried on any part; `part`, the grasps on the row's part, lifted or not; and "
    "`lenient`, the same grasps lifted under `sim=lenient` (fixed 0.25 kg, friction 0.5, 40 N a "
    "finger, panda.urdf's torsional pad friction, no transport, any part counts) with its "
    "interval. The grasps come from the noisy, segmented scans in both."
)


FAILURES_TEXT = (
    "Ours' trials that did not lift, per row, by the lift test's label: `closed_on_air` (the "
    "fingers closed without material between them: the grasp was not on the part), `dropped` "
    "and `not_lifted` (closed on material, but the object rose less than half of, or less than, "
    "the lift it must reach), `lost_contact` (lifted with a finger off the object), "
    "`dropped_in_transport`, `slipped`, `swung` (lost, slid or turned in the hand while carried), "
    "`off_part` (held, but not on the row's part), `no_grasp` "
    "(the fit was rejected: fit error above "
    "`max_fit_error`). The fit errors are medians over the accepted grasps (artifacts/transfer/"
    "grasps.json, artifacts/evaluate/trials.json): failures well above the lifts' median are "
    "fits that settled on another part of the object."
)


def _methods(evaluate: dict) -> list[str]:
    """Table 3's methods (the ablations have their own table)."""
    found = {m for per_method in evaluate.values() for m in per_method}
    nocs = sorted((m for m in found if m.startswith("nocs-")), key=lambda m: int(m.split("-")[1]))
    return [m for m in ("ours", "naive", "ndf", "ndf-cad", "expert") if m in found] + nocs


def ndf_training_line(ws: Workspace) -> str:
    """The NDF baseline's occupancy network in one sentence (metrics/train_ndf.json)."""
    m = io.read_json(ws.metrics_file("train_ndf"))
    return (
        f"NDF occupancy network (baseline, docs/ndf.md): {m['training_shapes']} training mugs "
        f"({m['extra_shapes']} extra procedural), {m['steps']} steps in {m['train_wall_s']:.0f} s; "
        f"occupancy IoU {m['val_iou']:.2f} (accuracy {m['val_accuracy']:.2f}) "
        f"on {m['val_shapes']} held-out mugs."
    )


def splits_text(prepare: dict, seeds: dict) -> str:
    """Objects per split and family, and the seeds each split comes from."""
    per = prepare.get("objects_per_split", {})
    parts = [
        f"{split}: " + ", ".join(f"{f} {n}" for f, n in sorted(per[split].items()))
        for split in ("train", "val", "test")
        if split in per
    ]
    return (
        "Objects per split (data/meshes/index.json): " + "; ".join(parts) + ". "
        f"Train and val objects come from seed {seeds['seed']}, test objects from their own stream, seed "
        f"{seeds['test_seed']} (no two objects share a seed: stage prepare checks it). Val and "
        "test objects are "
        f"scanned and lifted at {seeds['scan_yaws']} seeded random yaws each (scan seed "
        f"{seeds['scan_seed']})."
    )


def tune_text(tune: dict) -> str:
    """Which choices were made on val, and the values chosen."""
    c = tune["chosen"]
    pats = ", ".join(f"{r} {p}" for r, p in sorted(c["patterns"].items()))
    fits = ", ".join(
        f"{s}: scale prior {v.get('scale_prior', 'anchor')}, sphere_radius {v['sphere_radius']:g}, "
        f"prune_keep {v['prune_keep']}"
        for s, v in sorted(c["surfaces"].items())
    )
    own = "; ".join(
        f"{r} "
        + ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in sorted(f.items()))
        for r, f in sorted(c.get("row_fit", {}).items())
    )
    if own:
        fits += f"; rows that keep their own (val showed it: tune.row_margin) - {own}"
    per_row = ", ".join(f"{r} {k}" for r, k in sorted(tune["objects"].items()))
    cloud = ", ".join(c["cloud_opening_surfaces"] or []) or "no surface"
    nocs = ", ".join(c.get("nocs_cloud_opening_surfaces") or []) or "no surface"
    select = c.get("select") or {}  # absent from files written before the read-out was chosen
    feasible = ", ".join(x for x, v in sorted(select.items()) if v == "feasible") or "no surface"
    m = c["max_fit_error"]  # surface -> threshold (a number in files of format /1)
    max_errors = ", ".join(f"{s} {v:g}" for s, v in sorted(m.items())) if isinstance(m, dict) else f"{m:g}"
    gain = (
        f" A step moved off the value in force only on at least {tune['min_gain']} more val successes"
        " (tune.min_gain)."
        if "min_gain" in tune
        else ""
    )
    return (
        f"Tuned on val (stage `tune`; val objects per row: {per_row}; {tune['yaws']} yaw(s) each; "
        f"{tune['settings_tried']} row settings "
        f"tried; metrics/tune.json holds every setting's val success): each row's candidate pattern "
        f"(`location` = the object type's declared grasp location) - {pats}; per surface - {fits}; "
        f"opening read off the cloud on: {cloud} (NOCS, on its own val trials: {nocs}); "
        f"grasp from the lowest-error candidate that passes the feasibility checks (transfer.select "
        f"feasible) on: {feasible}; "
        f"max_fit_error {max_errors}.{gain} No setting was chosen on test objects."
    )


def auto_text(auto: dict) -> str:
    cal = ", ".join(
        f"{s} {m['successes']}/{m['n']} lifted, b {m['b']:.2f}, c {m['c']:.2f}"
        for s, m in sorted(auto["calibration"].items())
    )
    gain = f"at least {auto['min_gain']} " if "min_gain" in auto else ""
    chosen = (
        f"`{auto['rule']}`, the configured rule"
        if auto["rule"] == auto["configured_rule"]
        else f"`{auto['rule']}` (configured: `{auto['configured_rule']}`; val showed {gain}more lifts)"
    )
    groups = "".join(
        f" Group `{g}` ({m['objects']} objects, `auto.groups`): the test objects of that group "
        "of data.prepare.external, scored apart from test; the group's val objects are among "
        "the val objects, calibrated and chosen on as they are."
        for g, m in auto.get("groups", {}).items()
    )
    return (
        "Stage `auto` fits every surface model to each object's first scanned yaw, as "
        "`--surface auto` does for an object of unknown type (ring candidates, each surface's "
        "val-chosen fitting settings), checks each best grasp on the cloud (material between the "
        "pads, a clear approach) and lifts it. Calibrated on val (every val object of every "
        "family; per surface a logistic model of the lift, sigmoid(a + b ln(fit error) + c "
        f"feasible): {cal}); rule in force "
        f"{chosen}. A pick succeeds when its grasp is accepted and lifts; test: the first "
        "`auto.test_objects` test objects of each family." + groups
    )


def nocs_yaws(evaluate: dict) -> list[int]:
    return sorted(
        {
            int(m.split("-")[1])
            for per_method in evaluate.values()
            for m in per_method
            if m.startswith("nocs-")
        }
    )


def expert_rows_text(evaluate: dict, tune: dict) -> str:
    """What the rows with an ``expert`` column are (the real development set's), and whether
    stage tune saw val objects of them (``tune``: metrics/tune.json)."""
    rows = [r for r, m in evaluate.items() if "expert" in m]
    if not rows:
        return ""
    tuned = ", ".join(f"{r}: {tune['objects'][r]}" for r in rows if r in tune.get("rows", {}))
    val = (
        f"Their val objects ({tuned}) join stage "
        "tune's evidence as every row's do; the figures here are the test objects'."
        if tuned
        else "They have no val objects: nothing is chosen on them."
    )
    return (
        f"Rows {', '.join(rows)}: meshes no one on this project made (the real development set, "
        "data/real/README.md), fitted with the same models and each surface's val choices. "
        f"{val} A development set: its figures were watched while the method changed, so they "
        "are not held out as the procedural test rows are. `expert` lifts each object's "
        "annotated grasp at the scanned pose: what a perfect transfer would reach."
    )


def build_report(ws: Workspace, out: Path, sim_thresholds: dict, experiment_note: str, seeds: dict) -> dict:
    """Write report.md and the PNG plots into ``out``; returns a few headline figures.
    ``seeds``: data.prepare.seed, test_seed, sim.scan_seed, scan_yaws (stated with the splits)."""
    align = io.read_json(ws.metrics_file("align"))
    prepare = io.read_json(ws.metrics_file("prepare"))
    tune = io.read_json(ws.metrics_file("tune"))
    auto = io.read_json(ws.metrics_file("auto"))
    cloud_opening_surfaces = tuple(tune["chosen"]["cloud_opening_surfaces"] or ())
    nocs_opening_surfaces = tuple(tune["chosen"].get("nocs_cloud_opening_surfaces") or ())
    precision = io.read_json(ws.metrics_file("precision"))
    # Rows only: the metrics file also holds the stage's wall time.
    evaluate = {row: m for row, m in io.read_json(ws.metrics_file("evaluate")).items() if isinstance(m, dict)}
    train = {s: io.read_json(ws.metrics_file(f"train_{s}")) for s in SURFACES}
    trials = io.read_json(ws.trials_file)["trials"]
    methods = _methods(evaluate)
    plots.success_vs_nocs_yaw(evaluate, nocs_yaws(evaluate), out / PLOTS[0])
    plots.precision_vs_yaw(precision, out / PLOTS[1])
    plots.time_vs_candidates(precision["time_s"], out / PLOTS[2])
    plots.auto_calibration(auto, out / PLOTS[3])
    plots.table3_success(evaluate, out / PLOTS[4])
    commit = git_commit(ws.root) or "unknown (not a git checkout)"
    text = (
        "\n\n".join(
            part
            for part in [
                "# surfgrasp report",
                (
                    f"Commit `{commit}`, {experiment_note}; Python {platform.python_version()} on "
                    f"{platform.machine()}. "
                    "The resolved configuration is `params.yaml` of that commit."
                ),
                "## Data splits and the validation pass",
                splits_text(prepare, seeds),
                tune_text(tune),
                "## Training (local-surface models)",
                tables.markdown_table(
                    [
                        "surface",
                        "objects",
                        "steps",
                        "median grasp position error (cm)",
                        "median orientation error (deg)",
                        "final SDF L1",
                    ],
                    [
                        [
                            s,
                            m["objects"],
                            m["steps"],
                            m["grasp_pos_err_median_cm"],
                            m["grasp_rot_err_median_deg"],
                            f"{m['final_sdf_loss']:.4f}",
                        ]
                        for s, m in train.items()
                    ],
                ),
                ndf_training_line(ws),
                "## Table 1: shape alignment (two-way Chamfer x 1e-3)",
                (
                    "Objects: the first `align.shapes_per_category` of each family that stage "
                    "`sample` sampled, in data/meshes/index.json order (train, then val; test "
                    "objects have no SDF samples); Table 1 scores shape alignment, not grasp "
                    "transfer, and chooses nothing. Mean ± std over `align.repeats` repetitions "
                    "(the demo runs 1, so its std is 0)."
                ),
                tables.table1(align),
                "## Table 2: spatial precision on mug handles",
                (
                    "Test split: the test mugs (seed stream data.prepare.test_seed), each one's first "
                    "scanned yaw."
                ),
                "Normalised error: position and orientation errors divided by the table's maxima, averaged.",
                tables.table2(precision),
                "Time per object: "
                + ", ".join(
                    f"{k} candidates {v:.2f} s"
                    for k, v in sorted(precision["time_s"].items(), key=lambda kv: int(kv[0]))
                )
                + " (paper: 4.62 s for 8 on a GPU).",
                tables.ndf_timing(precision),
                f"![precision]({PLOTS[1]})  ![time]({PLOTS[2]})",
                "## Table 3: grasp success % [95% interval over objects] / post-grasp motion (cm)",
                (
                    "Test split; n = trials = test objects x yaws per row (ours, naive, NDF); the "
                    "interval is over the objects (their yaws are not independent trials: Wilson's "
                    "at the design-effect sample size, docs/method.md). NOCS runs on each object's first "
                    "`transfer.nocs.scan_yaws` scanned yaw(s) (column n NOCS): its variable is the yaw "
                    "error of the pose it is given, and the paper's n is the objects. "
                    "Settings: those chosen on val (above)."
                ),
                "Success: after closing, lifting by {lift_height_m} m and holding {hold_s} s, the "
                "object rose by at least "
                "{success_lift_fraction:.0%} of the lift and both fingers are within "
                "{success_contact_dist_m} m of it; it stayed held, without slipping or swinging past "
                "the limits, while carried sideways and stopped; and the grasp is on the part its row "
                "asks for. Each trial's mass and friction are drawn from the object's family, the "
                "scans have depth noise and the object is segmented from the scene by the project's "
                "own pipeline (docs/method.md, 'The lift test as a robot meets it'). "
                "Post-grasp motion: the object's displacement between before the approach and after closing, "
                "averaged over the successful trials. Gripper opening: each method's own (the "
                "anchor's, scaled by the "
                "method's size estimate), except for {surfaces} grasps, which every method but NOCS "
                "opens as wide as the cloud's material between the fingers needs; NOCS, by its own "
                "rule chosen on its val trials, opens so for {nocs} grasps.".format(
                    surfaces=", ".join(cloud_opening_surfaces) or "no",
                    nocs=", ".join(nocs_opening_surfaces) or "no",
                    **sim_thresholds,
                ),
                tables.table3(evaluate, methods),
                f"![Table 3]({PLOTS[4]})  ![success against NOCS yaw error]({PLOTS[0]})",
                expert_rows_text(evaluate, tune),
                "The paper's Table 3 (success % / motion cm; 0 deg to 80 deg yaw error for NOCS):",
                tables.table3_paper(evaluate),  # and our rows the paper has not, with "—"
                paper.TABLE3_NOCS_NOTE,
                "Below the paper:\n"
                + (
                    "\n".join(tables.below_paper(evaluate))
                    or "- none (every row and method at or above the paper's success)"
                ),
                "### The lift test: success, its parts and the lenient test",
                LIFT_TEST_TEXT,
                tables.lift_test_table(evaluate),
                "### Where ours loses",
                "\n".join(tables.where_ours_loses(evaluate, trials, precision))
                or "- nowhere: no baseline above ours, no row below the paper",
                "### Where ours fails",
                FAILURES_TEXT,
                tables.failure_table(trials, read_grasps(ws)),
                "## Choosing the surface (`--surface auto`)",
                auto_text(auto),
                tables.auto_table(auto),
                f"![calibration]({PLOTS[3]})",
                "## Ablations (test split, each object's first yaw)",
                tables.ablation_table(evaluate),
            ]
            if part  # a section with nothing to say (no expert rows) is left out
        )
        + "\n"
    )
    io.write_text(out / REPORT_FILE, text)
    ours = [m["ours"]["success_rate"] for m in evaluate.values() if "ours" in m]
    return {
        "rows": len(evaluate),
        "ours_success_min": min(ours) if ours else 0.0,
        "ours_success_mean": sum(ours) / len(ours) if ours else 0.0,
    }
