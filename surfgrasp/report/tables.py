"""Markdown tables of the paper's three experiments, ours beside the paper's numbers."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from statistics import median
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
        rows.append(
            [
                category,
                f"{m['recon_chamfer_mean']:.2f} ± {m['recon_chamfer_std']:.2f}",
                f"{m['perturbed_chamfer_mean']:.2f} ± {m['perturbed_chamfer_std']:.2f}",
            ]
        )
    ours = markdown_table(["category (ours, procedural)", "reconstructed", "perturbed"], rows)
    theirs = markdown_table(
        ["category (paper, ShapeNet)", "reconstructed", "perturbed"],
        [[k, v[0], v[1]] for k, v in paper.TABLE1.items()],
    )
    return ours + "\n\n" + theirs


def precision_methods(precision: Mapping[str, Any]) -> list[str]:
    """Table 2's methods in the stage's order (older metrics files: ours and naive)."""
    return list(precision.get("methods", [m for m in ("ours", "naive") if m in precision]))


def table2(precision: Mapping[str, Any]) -> str:
    """Spatial precision and lift success per yaw perturbation, ours beside the paper's full
    Table 2 (ours, NDF, naive), then our median errors."""
    methods = precision_methods(precision)
    yaws = [str(y) for y in paper.TABLE2_YAWS]

    def ours_cell(method: str, y: str) -> str:
        c = precision.get(method, {}).get(y)
        if c is None:
            return "-"
        text = f"{c['normalized_err_mean']:.2f} ± {c['normalized_err_std']:.2f}"
        if "success_rate" in c:
            text += f" / {100 * c['success_rate']:.0f} [{100 * c['ci_low']:.0f}, {100 * c['ci_high']:.0f}]"
        return text

    header = (
        ["yaw"] + methods + [f"paper {m}" + (" (CAD points)" if m == "ndf" else "") for m in paper.TABLE2]
    )
    rows = [
        [f"{y}°"]
        + [ours_cell(m, y) for m in methods]
        + [f"{v[i][0]:.2f} ± {v[i][1]:.1f} / {v[i][2]}" for v in paper.TABLE2.values()]
        for i, y in enumerate(yaws)
    ]
    medians = markdown_table(
        ["yaw"] + [f"{m} (cm / deg)" for m in methods],
        [
            [f"{y}°"]
            + [
                f"{c['pos_err_median_cm']:.2f} / {c['rot_err_median_deg']:.1f}"
                if (c := precision.get(m, {}).get(y))
                else "-"
                for m in methods
            ]
            for y in yaws
        ],
    )
    caption = (
        f"Cells: normalised error mean ± std (the table's worst cell is 1) / lift success % "
        f"[95% Wilson interval], {precision.get('objects', '?')} test mugs per cell (the test mugs "
        "with an annotated expert handle grasp; an imported mesh without one is in Table 3 only); "
        "`ours` and NDF start from "
        "candidates around the expert grasp at 0°, `ours-ring` from the Table 3 ring. The paper's "
        f"cells: {paper.TABLE2_OBJECTS} mugs, NDF on points sampled from the CAD model "
        "(our `ndf-cad`; `ndf` runs on the wrist-camera scan)."
    )
    return (
        caption
        + "\n\n"
        + markdown_table(header, rows)
        + "\n\nMedian position / orientation error:\n\n"
        + medians
    )


def interval(m: Mapping[str, Any]) -> tuple[float, float]:
    """A success summary's 95% interval: over objects where it has one (eval/stats.py
    object_interval: yaws of one object are not independent), else Wilson's over trials."""
    if "object_ci_low" in m:
        return m["object_ci_low"], m["object_ci_high"]
    return m["ci_low"], m["ci_high"]


def _cell(m: Mapping[str, Any] | None) -> str:
    if m is None:
        return "-"
    low, high = interval(m)
    return (
        f"{100 * m['success_rate']:.0f} [{100 * low:.0f}, {100 * high:.0f}] / "
        f"{_fmt(m['post_grasp_motion_cm'])}"
    )


def _rows(evaluate: Mapping[str, Any]):
    return [(row, pm) for row, pm in evaluate.items() if isinstance(pm, Mapping)]


def ndf_timing(precision: Mapping[str, Any]) -> str:
    """One sentence: NDF's time per transfer (scan, CAD) beside the paper's."""
    t = precision.get("ndf_time_s")
    if not t:
        return "NDF: not run (no trained model in artifacts/models/ndf)."
    parts = [f"{m} {v['per_transfer_mean']:.2f} s" for m, v in t.items()]
    any_v = next(iter(t.values()))
    return (
        f"NDF time per transfer ({any_v['starts']} starts x {any_v['steps']} steps in one batch): "
        + ", ".join(parts)
        + f" (paper: {paper.TABLE2_TIME_S['ndf']} s for 8 poses, ours "
        f"{paper.TABLE2_TIME_S['ours']} s). `ndf` runs on the wrist-camera scan, `ndf-cad` on points "
        "sampled from the mesh at the true pose, as the paper ran NDF."
    )


def table3(evaluate: Mapping[str, Any], methods: list[str]) -> str:
    """Grasp success (% with 95% Wilson interval) / post-grasp motion (cm) per row and method;
    n is the number of trials (objects x yaws) of ours, n NOCS that of each NOCS column."""
    nocs = [m for m in methods if m.startswith("nocs-")]
    header = ["row", "n"] + (["n NOCS"] if nocs else []) + methods
    rows = []
    for row, per_method in _rows(evaluate):
        first = per_method.get("ours") or next(iter(per_method.values()), {})
        n_nocs = [per_method.get(nocs[0], {}).get("n", 0)] if nocs else []
        rows.append([row, first.get("n", 0)] + n_nocs + [_cell(per_method.get(m)) for m in methods])
    return markdown_table(header, rows)


def _paper_cell(v) -> str:
    return f"{v[0]} / {_fmt(v[1])}"


NO_PAPER_VALUE = "—"
# Table 3 rows of ours that the paper does not have, and why they are there; table3_paper
# lists them with NO_PAPER_VALUE in every paper column (a row missing here: "not in the paper").
NOT_IN_PAPER = {
    "boxes-cylinder": "not in the paper: a row added to its six, the cylinder model on boxes",
    "cans-cylinder": "not in the paper: a row added to its six, the cylinder model on cans",
    "cups-handle": (
        "not in the paper: sizes below the mugs' (espresso to tea cups, handles about half a "
        "mug's): the handle model, trained on mugs and 3 train cups and pitchers, on new cups"
    ),
    "pitchers-handle": (
        "not in the paper: sizes above the mugs' (jugs, handles about twice a mug's): the handle "
        "model, trained on mugs and 3 train cups and pitchers, on new pitchers"
    ),
    "real-handle": (
        "not in the paper: the real development set's mugs and pitcher (pybullet_data's, "
        "Meta-World's and YCB's meshes, data/real/README.md); a development set"
    ),
    "real-rim": (
        "not in the paper: the real development set's mugs, cups and bowl (pybullet_data's, "
        "Meta-World's and YCB's meshes); a development set"
    ),
    "real-cylinder": (
        "not in the paper: the real development set's bottles, cans and boxes (robosuite's and "
        "YCB's meshes); a development set"
    ),
}


def not_in_paper(rows: Iterable[str]) -> list[str]:
    """The rows of ``rows`` that the paper's Table 3 does not have, in their order."""
    return [r for r in rows if r not in paper.TABLE3]


def table3_paper(rows: Iterable[str] = ()) -> str:
    """The paper's full Table 3: ours and NOCS at every yaw error, success % / motion cm; then
    each of our ``rows`` that the paper does not have, with NO_PAPER_VALUE in its columns and a
    note below the table saying why the row is there (NOT_IN_PAPER)."""
    header = ["row (paper)", "objects", "ours"] + [f"NOCS-{y}" for y in paper.TABLE3_NOCS_YAWS]
    extra = not_in_paper(rows)
    table = markdown_table(
        header,
        [
            [row, v["n"], _paper_cell(v["ours"])] + [_paper_cell(c) for c in v["nocs"]]
            for row, v in paper.TABLE3.items()
        ]
        + [[row] + [NO_PAPER_VALUE] * (len(header) - 1) for row in extra],
    )
    if not extra:
        return table
    notes = "\n".join(f"- {row}: {NOT_IN_PAPER.get(row, 'not in the paper')}" for row in extra)
    return f"{table}\n\nRows not in the paper ({NO_PAPER_VALUE} in its columns):\n{notes}"


def below_paper(evaluate: Mapping[str, Any]) -> list[str]:
    """One line per row and method (ours, NOCS-e) whose success is below the paper's, naming
    whether the paper's figure lies outside our 95% interval (:func:`interval`)."""
    lines = []
    for row, per_method in _rows(evaluate):
        ref = paper.TABLE3.get(row)
        if ref is None:
            continue
        pairs = [("ours", ref["ours"])] + [
            (f"nocs-{y}", c) for y, c in zip(paper.TABLE3_NOCS_YAWS, ref["nocs"])
        ]
        for method, (pct, _) in pairs:
            m = per_method.get(method)
            if m is None or 100 * m["success_rate"] >= pct:
                continue
            outside = 100 * interval(m)[1] < pct
            ours = 100 * m["success_rate"]
            shown = f"{ours:.0f}" if round(ours) < pct else f"{ours:.1f}"  # 90.9, not "91 below 91"
            lines.append(
                f"- {row} {method}: {shown}% (n={m['n']}) below the paper's {pct}%"
                + (" (outside our 95% interval)" if outside else " (within our 95% interval)")
            )
    return lines


ABLATIONS = (
    "ours-yaw0",
    "ours-ring",
    "candidates-only",
    "ours-ideal-sensing",
    "ours-full",
    "ours-film",
    "ours-lowrank",
)
ABLATION_NOTES = {
    "ours-yaw0": "ours (the settings chosen on val), on the same trials as the ablations",
    "ours-ring": "ours with the ring for every row and transfer.fit as configured: none of the val choices",
    "candidates-only": "the chosen candidate frames without any fitting (best by distance to the cloud)",
    "ours-ideal-sensing": (
        "ours on the same yaw scanned with the simulator's segmentation mask and exact depth "
        "(the sensing before issue 36): what noise and segmentation cost"
    ),
    "ours-full": "ours with a surface model trained with model.hyper.mode full (ours: film)",
    "ours-film": "ours with a surface model trained with model.hyper.mode film",
    "ours-lowrank": "ours with a surface model trained with model.hyper.mode lowrank",
}


def ablation_table(evaluate: Mapping[str, Any]) -> str:
    """The ablation methods per row (each object's first yaw), success % [CI] / motion cm."""
    present = [m for m in ABLATIONS if any(m in pm for _, pm in _rows(evaluate))]
    header = ["row", "n"] + present
    rows = []
    for row, per_method in _rows(evaluate):
        first = per_method.get("ours-yaw0") or {}
        rows.append([row, first.get("n", 0)] + [_cell(per_method.get(m)) for m in present])
    legend = "\n".join(f"- `{m}`: {ABLATION_NOTES[m]}" for m in present)
    return markdown_table(header, rows) + "\n\n" + legend


AUTO_RULE_NOTES = {
    "calibrated_feasible": "highest calibrated lift chance among the feasible grasps",
    "calibrated": "highest calibrated lift chance",
    "raw_feasible": "lowest raw fit error among the feasible grasps",
    "raw": "lowest raw fit error (the previous `--surface auto`)",
}


def auto_table(auto: Mapping[str, Any]) -> str:
    """`--surface auto` per rule on val, test and each scored group (``auto.groups``): % of
    objects whose pick lifts [CI], n; the picks per family on test and on each group."""
    cols = [(s, auto[s]) for s in ("val", "test") if s in auto]
    cols += [(f"group {g}", m) for g, m in auto.get("groups", {}).items()]
    header = ["rule"] + [f"{name} (n)" for name, _ in cols]

    def cell(m: Mapping[str, Any]) -> str:
        return f"{100 * m['success_rate']:.0f} [{100 * m['ci_low']:.0f}, {100 * m['ci_high']:.0f}] ({m['n']})"

    rows = [
        [f"`{r}`{' (in force)' if r == auto['rule'] else ''}: {note}"]
        + [cell(m["rules"][r]) for _, m in cols]
        for r, note in AUTO_RULE_NOTES.items()
        if all(r in m["rules"] for _, m in cols)
    ]
    rows.append(["oracle: some surface's grasp lifts"] + [cell(m["oracle"]) for _, m in cols])

    def family_table(fam: Mapping[str, Any]) -> str:
        fam_rows = [
            [
                f,
                m["n"],
                f"{100 * m['success_rate']:.0f}",
                f"{100 * m['oracle']:.0f}",
                ", ".join(f"{s} {k}" for s, k in sorted(m["picked"].items())),
            ]
            for f, m in fam.items()
        ]
        return markdown_table(["family", "n", "picked lifts %", "oracle %", "picked"], fam_rows)

    per_family = [("Test objects", auto.get("test", {}).get("families", {}))]
    per_family += [(f"Objects of group `{g}`", m["families"]) for g, m in auto.get("groups", {}).items()]
    feas = [
        f"{name}: {m['feasibility']['working_not_feasible']} of {m['feasibility']['working']} "
        f"grasps that lift and {m['feasibility']['failing_not_feasible']} of "
        f"{m['feasibility']['failing']} that do not were judged not feasible"
        for name, m in cols
    ]
    return (
        markdown_table(header, rows)
        + "".join(
            f"\n\n{what} per family under the rule in force (% lifted, oracle %, surfaces picked):\n\n"
            + family_table(fam)
            for what, fam in per_family
        )
        + "\n\nFeasibility check: "
        + "; ".join(feas)
        + "."
    )


def failure_table(trials: Iterable[Mapping[str, Any]], grasps: Iterable[Mapping[str, Any]]) -> str:
    """Where ours fails, per row: the trials that did not lift by cause (the lift test's
    label; ``no_grasp``: the fit was rejected), and the median fit error of the accepted
    grasps that lifted and of those that did not. A row whose failures have a clearly
    larger fit error than its lifts is one where fits converged on the wrong part."""
    fit = {
        (g["row"], g["object"], int(g.get("yaw_index", 0))): float(g["fit_error"])
        for g in grasps
        if g["method"] == "ours" and g.get("accepted") and g.get("fit_error") is not None
    }
    per_row: dict[str, list[Mapping[str, Any]]] = {}
    for t in trials:
        if t["method"] == "ours":
            per_row.setdefault(t["row"], []).append(t)
    rows = []
    for row, ts in sorted(per_row.items()):
        causes: dict[str, int] = {}
        lifted_err, failed_err = [], []
        for t in ts:
            err = fit.get((row, t["object"], int(t["yaw_index"])))
            if t["success"]:
                lifted_err += [err] if err is not None else []
                continue
            causes[t["failure"]] = causes.get(t["failure"], 0) + 1
            failed_err += [err] if err is not None else []
        failed = sum(causes.values())
        rows.append(
            [
                row,
                len(ts),
                failed,
                ", ".join(f"{c} {n}" for c, n in sorted(causes.items(), key=lambda kv: (-kv[1], kv[0])))
                or "-",
                _fmt(median(lifted_err), 3) if lifted_err else "-",
                _fmt(median(failed_err), 3) if failed_err else "-",
            ]
        )
    return markdown_table(
        ["row", "trials", "failed", "failures by cause", "fit error: lifted", "fit error: failed"], rows
    )


LIFT_TEST_METHODS = ("ours", "naive", "nocs-0", "ndf", "expert")


def lift_test_table(evaluate: Mapping[str, Any], methods: Iterable[str] = LIFT_TEST_METHODS) -> str:
    """Per row and method: success % [95% interval] under the default lift test, its two
    parts (lifted and carried on any part; the grasp on the row's part) and the success of
    the same grasps under ``sim=lenient`` with its interval."""
    present = [m for m in methods if any(m in pm for _, pm in _rows(evaluate))]
    rows = []
    for row, per_method in _rows(evaluate):
        cells = []
        for m in present:
            c = per_method.get(m)
            if c is None:
                cells.append("-")
                continue
            low, high = interval(c)
            text = (
                f"{100 * c['success_rate']:.0f} [{100 * low:.0f}, {100 * high:.0f}]"
                f" · lift {100 * c.get('lift_rate', c['success_rate']):.0f}"
                f" · part {100 * c.get('on_part_rate', 1.0):.0f}"
            )
            lenient = c.get("lenient")
            if lenient:
                lo, hi = interval(lenient)
                text += f" · lenient {100 * lenient['success_rate']:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]"
            cells.append(text)
        first = per_method.get("ours") or next(iter(per_method.values()), {})
        rows.append([row, first.get("n", 0)] + cells)
    return markdown_table(["row", "n"] + present, rows)


def _failure_causes(trials: Iterable[Mapping[str, Any]], method: str = "ours") -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = {}
    for t in trials:
        if t["method"] == method and not t["success"]:
            causes = out.setdefault(t["row"], {})
            causes[t["failure"]] = causes.get(t["failure"], 0) + 1
    return out


def where_ours_loses(
    evaluate: Mapping[str, Any],
    trials: Iterable[Mapping[str, Any]],
    precision: Mapping[str, Any] | None = None,
) -> list[str]:
    """One line per cell where a baseline's success is above ours (saying whether the two
    95% intervals overlap) and per cell where ours is below the paper, each with ours' failure
    causes in that row (the lift test's labels); then each Table 2 yaw where a method's
    normalised error is below ours'."""
    causes = _failure_causes(trials)

    def cause(row: str) -> str:
        c = causes.get(row)
        if not c:
            return ""
        top = sorted(c.items(), key=lambda kv: (-kv[1], kv[0]))
        return "; ours' failures: " + ", ".join(f"{k} {n}" for k, n in top)

    lines = []
    for row, per_method in _rows(evaluate):
        ours = per_method.get("ours")
        if ours is None:
            continue
        for method, c in per_method.items():
            if method in ("ours", "expert", *ABLATIONS) or c["success_rate"] <= ours["success_rate"]:
                continue
            overlap = interval(c)[0] <= interval(ours)[1]
            lines.append(
                f"- {row}: {method} {100 * c['success_rate']:.0f}% (n={c['n']}) above ours "
                f"{100 * ours['success_rate']:.0f}% (n={ours['n']})"
                + (" (the intervals overlap)" if overlap else " (the intervals do not overlap)")
                + cause(row)
            )
    for line in below_paper(evaluate):
        row = line[2:].split(" ", 1)[0]
        if " ours:" in line:
            lines.append(line + cause(row))
    if precision:
        for y, cell in (precision.get("ours") or {}).items():
            if not isinstance(cell, Mapping) or "normalized_err_mean" not in cell:
                continue
            for m, per_yaw in precision.items():
                other = per_yaw.get(y) if isinstance(per_yaw, Mapping) else None
                if m == "ours" or not isinstance(other, Mapping) or "normalized_err_mean" not in other:
                    continue
                if other["normalized_err_mean"] < cell["normalized_err_mean"]:
                    lines.append(
                        f"- Table 2 at {y} deg: {m} normalised error {other['normalized_err_mean']:.2f} "
                        f"below ours {cell['normalized_err_mean']:.2f}"
                    )
    return lines
