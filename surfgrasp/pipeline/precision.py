"""Stage `precision`: spatial precision of the handle grasp on test mugs (paper Table 2).

Each mug's scan (stage `scan`) is turned about the vertical axis through its true origin
so that the mug stands at yaw 0 plus the perturbation (0, 10, ... deg); the expert grasp
is turned with it. This rotates the cloud rather than rescanning: the views' coverage is
the scan's, the pose is exact. Ours, naive and NDF (``ndf`` on the turned scan,
``ndf-cad`` on mesh points at the turned pose; transfer/ndf_runner.py) are compared
with the expert grasp.

Normalised error: per grasp, pos/P + rot/R, where P [cm] and R [deg] are the largest
cell means over the table (or ``pos_norm_cm``/``rot_norm_deg``), then divided by the
largest cell mean of that sum, so the worst cell is 1 (the paper's "maximum 1").
"""

from __future__ import annotations

import logging
import time

import numpy as np
import torch
from tqdm import tqdm

from surfgrasp import io
from surfgrasp.artifacts import Workspace, load_scan, object_seed, read_grasp, read_index
from surfgrasp.geometry.grasp import grasp_errors
from surfgrasp.geometry.transforms import transform_points, yaw_of, yaw_T
from surfgrasp.ndf.config import NdfTransferConfig
from surfgrasp.report.paper import TABLE2, TABLE2_YAWS
from surfgrasp.transfer.baselines import transfer_naive
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.ndf_runner import NdfRunner
from surfgrasp.transfer.ours import transfer_ours
from surfgrasp.transfer.surface_model import SurfaceModel, load_surface_model

log = logging.getLogger(__name__)


def turned(points: np.ndarray, T_W_O: np.ndarray, yaw_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 3), T_W_O) turned about the vertical axis through O's origin so that the
    object's yaw becomes ``yaw_rad``."""
    o = T_W_O[:3, 3]
    M = np.eye(4)
    M[:3, 3] = o
    M = M @ yaw_T(yaw_rad - yaw_of(T_W_O))
    M[:3, 3] -= M[:3, :3] @ o
    return transform_points(M, points), M @ T_W_O


def precision_objects(ws: Workspace, families: list[str], surface: str) -> list[str]:
    return [e["name"] for e in read_index(ws)
            if e["split"] == "test" and e["family"] in families and surface in e["grasps"]]


def evaluate_object(sm: SurfaceModel, ws: Workspace, name: str, cfg: TransferConfig, offset_m: float,
                    ndf: NdfRunner | None = None) -> dict:
    """Errors {method: {yaw_deg: (pos_m, rot_rad)}} of one object."""
    rec = load_scan(ws.scan_file(name))
    T_O_E = read_grasp(ws, name, cfg.precision.surface).T_obj_grasp
    out: dict = {"ours": {}, "naive": {}}
    for yaw in cfg.precision.yaws_deg:
        cloud, T_W_O = turned(rec.scan.points.astype(np.float64), rec.scan.T_W_O, np.radians(yaw))
        T_W_E = T_W_O @ T_O_E
        gen = torch.Generator().manual_seed(object_seed(cfg.seed, f"precision/{name}/{yaw:g}"))
        ours, _ = transfer_ours(sm, cloud, cfg, gen, offset_m)
        out["ours"][yaw] = grasp_errors(ours.T_world_grasp, T_W_E)
        out["naive"][yaw] = grasp_errors(transfer_naive(sm, cloud, offset_m).T_world_grasp, T_W_E)
        if ndf is not None and ndf.available:
            seed = object_seed(cfg.seed, f"precision/ndf/{name}/{yaw:g}")
            for r in ndf.transfer(ws, sm, name, cloud, T_W_O, seed, offset_m):
                out.setdefault(r.method, {})[yaw] = grasp_errors(r.T_world_grasp, T_W_E)
    return out


def time_candidates(sm: SurfaceModel, ws: Workspace, names: list[str], cfg: TransferConfig, offset_m: float) -> dict:
    """Mean wall time per object [s] of ours with each configured candidate count (yaw 0)."""
    from dataclasses import replace

    out = {}
    for n in cfg.precision.timing_counts:
        c = replace(cfg, candidates=replace(cfg.candidates, count=n, yaw_step_deg=360.0 / n))
        times = []
        for name in names:
            rec = load_scan(ws.scan_file(name))
            t0 = time.perf_counter()
            transfer_ours(sm, rec.scan.points.astype(np.float64), c, torch.Generator().manual_seed(0), offset_m)
            times.append(time.perf_counter() - t0)
        out[str(n)] = float(np.mean(times))
    return out


def methods_of(errs: list[dict]) -> list[str]:
    """The methods every object was evaluated with, in table order."""
    return [m for m in ("ours", "naive", "ndf", "ndf-cad") if all(m in e for e in errs)]


def summarise(errs: list[dict], cfg: TransferConfig) -> dict:
    """Per method and yaw: medians [cm, deg] and the normalised error's mean and std."""
    cells = {(m, y): np.array([[e[m][y][0] * 100, np.degrees(e[m][y][1])] for e in errs])
             for m in methods_of(errs) for y in cfg.precision.yaws_deg}
    P = cfg.precision.pos_norm_cm or max(v[:, 0].mean() for v in cells.values())
    R = cfg.precision.rot_norm_deg or max(v[:, 1].mean() for v in cells.values())
    raw = {k: v[:, 0] / max(P, 1e-9) + v[:, 1] / max(R, 1e-9) for k, v in cells.items()}
    top = max(float(v.mean()) for v in raw.values())
    out: dict = {m: {} for m in methods_of(errs)}
    for (m, y), v in cells.items():
        s = raw[(m, y)] / top
        out[m][f"{y:g}"] = {"pos_err_median_cm": float(np.median(v[:, 0])), "rot_err_median_deg": float(np.median(v[:, 1])),
                            "normalized_err_mean": float(s.mean()), "normalized_err_std": float(s.std())}
    out["normalisation"] = {"pos_cm": float(P), "rot_deg": float(R), "sum_max": top}
    return out


def markdown_table(summary: dict, yaws: list[float]) -> str:
    """Table 2 (normalised error, and median cm / deg) beside the paper's numbers."""
    head = "| method | " + " | ".join(f"{y:g} deg" for y in yaws) + " |"
    lines = [head, "|" + " --- |" * (len(yaws) + 1)]
    for m in [m for m in ("ours", "naive", "ndf", "ndf-cad") if m in summary]:
        cells = [summary[m][f"{y:g}"] for y in yaws]
        lines.append(f"| {m} (normalised) | " + " | ".join(f"{c['normalized_err_mean']:.2f} ± {c['normalized_err_std']:.2f}" for c in cells) + " |")
        lines.append(f"| {m} (median cm / deg) | " + " | ".join(f"{c['pos_err_median_cm']:.2f} / {c['rot_err_median_deg']:.1f}" for c in cells) + " |")
        if m not in PAPER_COLUMN:
            continue
        paper = [TABLE2[PAPER_COLUMN[m]][TABLE2_YAWS.index(int(y))] if int(y) in TABLE2_YAWS else None for y in yaws]
        lines.append(f"| {m} (paper) | " + " | ".join("-" if v is None else f"{v:.2f}" for v in paper) + " |")
    return "\n".join(lines) + "\n"


# The paper's column each of our methods stands beside (its NDF ran on CAD-sampled points).
PAPER_COLUMN = {"ours": "ours", "naive": "naive", "ndf-cad": "ndf"}


def run_precision(cfg: TransferConfig, offset_m: float, ws: Workspace, trace, progress: bool = True,
                  ndf_cfg: NdfTransferConfig | None = None) -> dict:
    p = cfg.precision
    sm = load_surface_model(ws, p.surface, quantile=cfg.candidates.size_quantile)
    names = precision_objects(ws, p.families, p.surface)
    if not names:
        raise ValueError(f"precision: no test objects of {p.families} with a '{p.surface}' expert grasp")
    ndf = NdfRunner.load(ws, ndf_cfg) if ndf_cfg is not None else None
    errs = [evaluate_object(sm, ws, n, cfg, offset_m, ndf)
            for n in tqdm(names, desc="precision", disable=not progress)]
    summary = summarise(errs, cfg)
    summary["time_s"] = time_candidates(sm, ws, names, cfg, offset_m)
    if ndf is not None and ndf.available:
        summary["ndf_time_s"] = ndf.time_stats()
    summary["objects"] = len(names)
    table = markdown_table(summary, p.yaws_deg)
    io.write_text(ws.precision_table, table)
    log.info("precision (Table 2):\n%s", table)
    for y in p.yaws_deg:
        trace.step(int(y))
        for m in methods_of(errs):
            trace.scalar(f"metrics/{m}/normalized_err", summary[m][f"{y:g}"]["normalized_err_mean"])
    return summary
