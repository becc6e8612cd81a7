"""PNG plots of the report (matplotlib, Agg backend: no display needed).

Every figure takes its colours from one palette (Okabe-Ito, safe for colour-blind readers):
``method_color`` gives a method the same colour in every figure, NOCS at each yaw error a
shade of its own sequential scale (cividis), and the paper's values are black open diamonds.
Each plotting function writes its PNG when given a path and returns the Figure; its artists
carry the method (or row) they draw as ``gid``, which ``figure_colors`` reads back."""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib import colormaps
from matplotlib.colors import to_hex, to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from surfgrasp import io
from surfgrasp.report import paper
from surfgrasp.report.tables import interval, precision_methods

# Okabe & Ito (2008): black, orange, sky blue, bluish green, yellow, blue, vermillion, reddish purple.
OKABE_ITO = ("#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7")
GREYS = ("#999999", "#666666", "#444444", "#BBBBBB")
PAPER_COLOR = "#000000"  # black is no method's: the paper's values
METHOD_COLORS = {
    "ours": "#D55E00",
    "naive": "#E69F00",
    "ndf": "#009E73",
    "ndf-cad": "#56B4E9",
    "expert": "#CC79A7",
    "ours-ring": "#0072B2",
    "ours-yaw0": "#F0E442",
    "candidates-only": GREYS[0],
    "ours-ideal-sensing": GREYS[1],
    "ours-full": GREYS[2],
}
METHOD_MARKERS = {"ours": "o", "naive": "s", "ndf": "v", "ndf-cad": "^", "expert": "P", "ours-ring": "X"}
METHOD_LABELS = {
    "ours": "ours",
    "naive": "naive",
    "nocs-0": "NOCS, 0° yaw error",
    "ndf": "NDF (scan)",
    "ndf-cad": "NDF (CAD points)",
    "expert": "expert (annotated grasp)",
}
NOCS_CMAP = "cividis"
NOCS_YAW_SCALE = 90.0  # yaw errors 0..90 deg span the scale's 0..0.9 (its light yellow end left out)
# Figure success_vs_nocs_yaw only: one colour per row within a panel (every line there is NOCS).
ROW_PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442", *GREYS)
SURFACE_ORDER = ("handle", "rim", "cylinder")
TABLE3_METHODS = ("ours", "naive", "nocs-0", "ndf", "ndf-cad", "expert")


def nocs_color(yaw: float) -> str:
    """NOCS at a yaw error (deg): its shade on the sequential scale, dark at 0 deg."""
    return to_hex(colormaps[NOCS_CMAP](0.9 * min(max(yaw, 0.0), NOCS_YAW_SCALE) / NOCS_YAW_SCALE))


def method_color(method: str) -> str:
    """The colour of ``method`` in every figure of the report: the palette's for the methods
    it names, NOCS's scale for ``nocs-<deg>``, and a grey picked by the name for any other."""
    if method in METHOD_COLORS:
        return METHOD_COLORS[method]
    if method.startswith("nocs-") and method[5:].isdigit():
        return nocs_color(int(method[5:]))
    return GREYS[zlib.crc32(method.encode()) % len(GREYS)]


def _marker(method: str) -> str:
    return "h" if method.startswith("nocs-") else METHOD_MARKERS.get(method, "o")  # "D": the paper


def surface_of(row: str) -> str:
    """A Table 3 row's surface type: the part of its name after the last '-'."""
    return row.rsplit("-", 1)[-1]


def rows_by_surface(rows: Iterable[str]) -> dict[str, list[str]]:
    """Rows grouped by surface type: handle, rim, cylinder, then any other, rows in given order."""
    groups: dict[str, list[str]] = {}
    for row in rows:
        groups.setdefault(surface_of(row), []).append(row)
    order = [s for s in SURFACE_ORDER if s in groups] + sorted(s for s in groups if s not in SURFACE_ORDER)
    return {s: groups[s] for s in order}


def _colors_of(artist) -> set[str]:
    if isinstance(artist, Line2D):
        candidates = [artist.get_color(), artist.get_markeredgecolor(), artist.get_markerfacecolor()]
    elif hasattr(artist, "get_facecolor"):  # collections (arrays of colours) and patches
        candidates = []
        for get in (artist.get_facecolor, artist.get_edgecolor):
            c = get()
            candidates += list(c) if getattr(c, "ndim", 1) == 2 else [c]
    else:
        return set()
    out = set()
    for c in candidates:
        if isinstance(c, str) and c.lower() == "none":
            continue
        rgba = to_rgba(c)
        if rgba[3] > 0:
            out.add(to_hex(rgba, keep_alpha=False))
    return out


def figure_colors(fig: Figure) -> list[dict[str, set[str]]]:
    """Per panel (the figure's axes in order): the colours drawn for each ``gid`` (a method,
    a row, or ``paper``); artists without a gid (reference lines) are left out."""
    panels = []
    for ax in fig.axes:
        by_gid: dict[str, set[str]] = {}
        for artist in [*ax.lines, *ax.collections, *ax.patches]:
            gid = artist.get_gid()
            if gid:
                by_gid.setdefault(gid, set()).update(_colors_of(artist))
        panels.append(by_gid)
    return panels


def _save(fig: Figure, path: Path | None) -> Figure:
    if path is not None:
        with io.atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
        plt.close(fig)  # out of pyplot's registry; the Figure stays readable
    return fig


def paper_success(row: str, method: str) -> float | None:
    """The paper's Table 3 success % of ``method`` (ours, nocs-<deg>) on ``row``, if it has it."""
    p = paper.TABLE3.get(row)
    if p is None:
        return None
    if method == "ours":
        return float(p["ours"][0])
    if method.startswith("nocs-") and method[5:].isdigit() and int(method[5:]) in paper.TABLE3_NOCS_YAWS:
        return float(p["nocs"][paper.TABLE3_NOCS_YAWS.index(int(method[5:]))][0])
    return None


def _paper_handle(label: str = "paper") -> Line2D:
    return Line2D([], [], ls="none", marker="D", mfc="none", mec=PAPER_COLOR, ms=8, mew=1.3, label=label)


def table3_success(evaluate: Mapping[str, Any], path: Path | None = None) -> Figure:
    """Table 3 at a glance: one panel per surface type; per row, ours and each baseline at its
    success % with its 95% interval (over objects where the metrics have it), dodged side by
    side; the paper's ours and NOCS 0 deg as black open diamonds where the paper has the row."""
    groups = rows_by_surface(r for r, pm in evaluate.items() if isinstance(pm, Mapping))
    widths = [max(len(rows), 2) for rows in groups.values()] or [2]
    fig, axes = plt.subplots(
        1,
        len(widths),
        figsize=(max(1.15 * sum(widths) + 1.5, 6.0), 4.8),
        sharey=True,
        squeeze=False,
        gridspec_kw={"width_ratios": widths},
    )
    drawn: list[str] = []
    for ax, (surface, rows) in zip(axes[0], groups.items()):
        methods = [m for m in TABLE3_METHODS if any(m in evaluate[r] for r in rows)]
        step = 0.8 / max(len(methods), 1)
        for j, m in enumerate(methods):
            dx = (j - (len(methods) - 1) / 2) * step
            xs, ys, lows, highs = [], [], [], []
            for i, row in enumerate(rows):
                c = evaluate[row].get(m)
                if c is None:
                    continue
                low, high = interval(c)
                rate = 100 * c["success_rate"]
                xs.append(i + dx)
                ys.append(rate)
                lows.append(max(rate - 100 * low, 0.0))
                highs.append(max(100 * high - rate, 0.0))
            color = method_color(m)
            bars = ax.errorbar(
                xs, ys, yerr=[lows, highs], fmt=_marker(m), color=color, ms=5, lw=1, capsize=2, label=m
            )
            for artist in bars.get_children():
                artist.set_gid(m)
            if m not in drawn:
                drawn.append(m)
            for i, row in enumerate(rows):
                value = paper_success(row, m)
                if value is not None:
                    ax.plot(
                        [i + dx],
                        [value],
                        ls="none",
                        marker="D",
                        mfc="none",
                        mec=PAPER_COLOR,
                        ms=8,
                        mew=1.3,
                        gid="paper",
                        label=f"paper {row} {m}",
                    )
        ax.set_xticks(range(len(rows)))
        ax.set_xticklabels([r.rsplit("-", 1)[0] for r in rows], rotation=30, ha="right")
        ax.set_xlim(-0.6, len(rows) - 0.4)
        ax.set_title(f"{surface} ({len(rows)} row{'s' if len(rows) != 1 else ''})")
        ax.grid(axis="y", lw=0.4, alpha=0.5)
    axes[0][0].set_ylabel("grasp success (%)")
    axes[0][0].set_ylim(-5, 105)
    handles = [
        Line2D(
            [], [], ls="none", marker=_marker(m), color=method_color(m), ms=6, label=METHOD_LABELS.get(m, m)
        )
        for m in drawn
    ]
    handles.append(_paper_handle("paper (ours, NOCS 0°)"))
    fig.subplots_adjust(bottom=0.25, top=0.87)
    ncol = max(2, min(len(handles), int(fig.get_figwidth() // 2.1)))
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=8, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(
        "Table 3: grasp success per row (bars: 95% interval, over objects where available)", fontsize=10
    )
    return _save(fig, path)


def success_vs_nocs_yaw(
    evaluate: Mapping[str, Any], nocs_yaws: list[int], path: Path | None = None
) -> Figure:
    """NOCS success against its yaw error, one panel per surface type and one line per row
    (colours per row within a panel: every line is NOCS); ours as a band (its 95% interval,
    dotted: its rate) in the row's colour; the paper's NOCS curve dashed where it has the row."""
    rows = [
        r
        for r, pm in evaluate.items()
        if isinstance(pm, Mapping) and any(f"nocs-{y}" in pm for y in nocs_yaws)
    ]
    groups = rows_by_surface(rows) or {"no NOCS rows": []}
    fig, axes = plt.subplots(
        1, len(groups), figsize=(max(4.3 * len(groups), 6.5), 5.0), sharey=True, squeeze=False
    )
    yaws_all = sorted({*nocs_yaws, *(paper.TABLE3_NOCS_YAWS if any(r in paper.TABLE3 for r in rows) else ())})
    for ax, (surface, panel_rows) in zip(axes[0], groups.items()):
        handles = []
        for k, row in enumerate(panel_rows):
            pm = evaluate[row]
            color = ROW_PALETTE[k % len(ROW_PALETTE)]
            yaws = [y for y in nocs_yaws if f"nocs-{y}" in pm]
            ax.plot(
                yaws,
                [100 * pm[f"nocs-{y}"]["success_rate"] for y in yaws],
                "o-",
                color=color,
                ms=4,
                lw=1.4,
                gid=row,
                label=row,
            )
            if "ours" in pm:
                low, high = interval(pm["ours"])
                ax.axhspan(100 * low, 100 * high, color=color, alpha=0.09, lw=0, gid=row, label=f"ours {row}")
                ax.axhline(100 * pm["ours"]["success_rate"], color=color, ls=":", lw=1, gid=row)
            if row in paper.TABLE3:
                ax.plot(
                    paper.TABLE3_NOCS_YAWS,
                    [v[0] for v in paper.TABLE3[row]["nocs"]],
                    "--",
                    marker="D",
                    mfc="none",
                    ms=5,
                    color=color,
                    lw=1,
                    gid=row,
                    label=f"paper {row}",
                )
            handles.append(Line2D([], [], color=color, marker="o", ms=4, label=row.rsplit("-", 1)[0]))
        if yaws_all:
            ax.set_xticks(yaws_all)
            ax.set_xlim(yaws_all[0] - 4, yaws_all[-1] + 4)
        ax.set_xlabel("NOCS yaw error (deg)")
        ax.set_title(surface)
        ax.grid(lw=0.4, alpha=0.5)
        if handles:
            ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    axes[0][0].set_ylabel("grasp success (%)")
    axes[0][0].set_ylim(-5, 105)
    styles = [
        Line2D([], [], color="0.35", marker="o", ms=4, label="NOCS (this run)"),
        Line2D([], [], color="0.35", ls="--", marker="D", mfc="none", ms=5, label="NOCS (paper)"),
        Patch(color="0.35", alpha=0.25, label="ours: 95% interval"),
        Line2D([], [], color="0.35", ls=":", label="ours: success"),
    ]
    fig.subplots_adjust(top=0.8, bottom=0.3)
    fig.legend(handles=styles, loc="upper center", ncol=len(styles), fontsize=8, bbox_to_anchor=(0.5, 0.94))
    fig.suptitle(
        "NOCS success vs yaw error; every line is NOCS, so colour is per row within a panel", fontsize=10
    )
    return _save(fig, path)


def precision_vs_yaw(precision: Mapping[str, Any], path: Path | None = None) -> Figure:
    """Table 2 per yaw perturbation, one line per method in its report colour: median position
    error and median orientation error with their interquartile bands (where the metrics have
    the quartiles), and the normalised error mean beside the paper's (dashed; the paper's NDF
    ran on CAD points: drawn in ndf-cad's colour)."""
    import numpy as np

    methods = [m for m in precision_methods(precision) if isinstance(precision.get(m), Mapping)]
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 3.8))
    panels = (
        ("pos_err_median_cm", "pos_err_quartiles_cm", "median position error (cm)"),
        ("rot_err_median_deg", "rot_err_quartiles_deg", "median orientation error (deg)"),
        ("normalized_err_mean", None, "normalised error (mean)"),
    )
    banded = False
    for ax, (key, qkey, ylabel) in zip(axes, panels):
        for m in methods:
            per_yaw = precision[m]
            yaws = sorted(int(y) for y in per_yaw if isinstance(per_yaw[y], Mapping) and key in per_yaw[y])
            color = method_color(m)
            ax.plot(
                yaws,
                [per_yaw[str(y)][key] for y in yaws],
                "-",
                marker=_marker(m),
                ms=4,
                color=color,
                gid=m,
                label=m,
            )
            quartiles = [per_yaw[str(y)].get(qkey) if qkey else None for y in yaws]
            if any(q is not None for q in quartiles):  # older metrics files have no quartiles
                q = np.array([qq if qq is not None else (np.nan, np.nan) for qq in quartiles], dtype=float)
                ax.fill_between(yaws, q[:, 0], q[:, 1], color=color, alpha=0.15, lw=0, gid=m)
                banded = True
        ax.set_xlabel("yaw perturbation (deg)")
        ax.set_ylabel(ylabel)
        ax.grid(lw=0.4, alpha=0.5)
    for theirs, ours in (("ours", "ours"), ("ndf", "ndf-cad"), ("naive", "naive")):
        axes[2].plot(
            paper.TABLE2_YAWS,
            [v[0] for v in paper.TABLE2[theirs]],
            "--",
            marker="D",
            mfc="none",
            ms=5,
            lw=1,
            color=method_color(ours),
            gid=ours,
            label=f"paper {theirs}",
        )
    for ax in axes:  # once every line is drawn: a bottom alone freezes the top
        ax.set_ylim(bottom=0)
    axes[0].set_title("position" + (" (band: quartiles)" if banded else ""))
    axes[1].set_title("orientation" + (" (band: quartiles)" if banded else ""))
    axes[2].set_title("normalised error, dashed: the paper's")
    handles = [
        Line2D([], [], color=method_color(m), marker=_marker(m), ms=5, label=METHOD_LABELS.get(m, m))
        for m in methods
    ]
    handles += [
        Line2D(
            [], [], color=method_color(ours), ls="--", marker="D", mfc="none", ms=5, label=f"paper: {label}"
        )
        for ours, label in (("ours", "ours"), ("ndf-cad", "NDF (CAD points)"), ("naive", "naive"))
    ]
    fig.tight_layout(rect=(0, 0.1, 1, 0.95))
    ncol = min(len(handles), 8)
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=8, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle("Table 2: spatial precision on mug handles", fontsize=10)
    return _save(fig, path)


def time_vs_candidates(times: Mapping[str, float], path: Path | None = None) -> Figure:
    """Transfer wall time per object against the number of candidates."""
    counts = sorted(int(k) for k in times)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(counts, [times[str(k)] for k in counts], "o-", color=method_color("ours"), gid="ours")
    ax.set_xlabel("candidates")
    ax.set_ylabel("time per object (s)")
    ax.set_ylim(bottom=0)
    ax.set_title("Transfer time vs number of candidates")
    return _save(fig, path)


def auto_calibration(auto: Mapping[str, Any], path: Path | None = None) -> Figure:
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
        color = ROW_PALETTE[i % len(ROW_PALETTE)]  # surfaces, not methods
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
    return _save(fig, path)
