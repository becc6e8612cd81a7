"""Stage `transfer`: grasps on the scanned test objects, per Table 3 row and method.

Methods: ``ours`` (batched candidate fitting), ``naive`` (the demo grasp reused in a
yaw-0 frame at the cloud's centroid), ``nocs_<e>deg`` (unit-cube normalisation given
the canonical yaw with error e) and, on ``ndf.transfer.rows``, ``ndf`` / ``ndf-cad``
(Neural Descriptor Fields on the scan / on mesh points; transfer/ndf_runner.py).
Output artifacts/transfer/grasps.json (README: format).
"""

from __future__ import annotations

import logging
from functools import partial

import numpy as np
import torch
from tqdm import tqdm

from surfgrasp.artifacts import ScanRecord, Workspace, load_scan, object_seed, read_index, write_grasps
from surfgrasp.config.schema import Config
from surfgrasp.geometry.transforms import yaw_of
from surfgrasp.tracking.trace import TRACE_SPACING_M
from surfgrasp.transfer.baselines import transfer_naive, transfer_nocs
from surfgrasp.transfer.config import RowSpec, TransferConfig, row_config
from surfgrasp.transfer.ndf_runner import NdfRunner
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.ours import transfer_ours
from surfgrasp.transfer.result import GraspResult
from surfgrasp.transfer.surface_model import ModelMissingError, SurfaceModel, load_surface_model
from surfgrasp.transfer.tracing import FitTracer, model_surface_points

log = logging.getLogger(__name__)

def load_models(ws: Workspace, surfaces: set[str], quantile: float) -> dict[str, SurfaceModel]:
    """The trained surface models among ``surfaces``; missing ones are skipped with a warning."""
    out = {}
    for s in sorted(surfaces):
        try:
            out[s] = load_surface_model(ws, s, quantile=quantile)
        except ModelMissingError as err:
            log.warning("transfer: %s; its rows are skipped", err)
    return out


def row_objects(index: list[dict], row: RowSpec) -> list[str]:
    return [e["name"] for e in index if e["split"] == "test" and e["family"] in row.families]


def transfer_all_methods(sm: SurfaceModel, rec: ScanRecord, cfg: TransferConfig, seed: int,
                         offset_m: float, tracer=None) -> list[GraspResult]:
    """Ours, naive and NOCS at every configured yaw error on one scan."""
    cloud = rec.scan.points.astype(np.float64)
    gen = torch.Generator().manual_seed(seed)
    every = max(1, cfg.fit.steps // max(1, cfg.trace_snapshots))
    ours, _ = transfer_ours(sm, cloud, cfg, gen, offset_m, tracer=tracer, snapshot_every=every)
    yaw = yaw_of(rec.scan.T_W_O)
    baselines = [transfer_naive(sm, cloud, offset_m)]
    baselines += [transfer_nocs(sm, cloud, yaw, e, offset_m) for e in cfg.nocs.yaw_errors_deg]
    # Every method opens the hand by the same rule (ours already did inside transfer_ours).
    return [ours] + [with_cloud_opening(r, cloud, cfg.opening, cfg.max_opening_m) for r in baselines]


def trace_object(trace, entity: str, rec: ScanRecord, results: list[GraspResult], i: int) -> None:
    offset = np.eye(4)
    offset[1, 3] = TRACE_SPACING_M * i
    trace.pose(entity, offset, static=True)
    trace.points(f"{entity}/cloud", rec.scan.points, radius=0.001, static=True)
    for r in results:
        if r.method in ("ours", "naive", "ndf"):
            trace.frame(f"{entity}/grasps/{r.method}", r.T_world_grasp, static=True, label=r.method)


def grasp_record(row: str, name: str, rec: ScanRecord, seed: int, r: GraspResult) -> dict:
    return {"row": row, "object": name, "object_seed": seed, "yaw_rad": rec.yaw,
            "T_world_object": rec.scan.T_W_O.tolist(), **r.to_json()}


def timing_stats(records: list[dict]) -> dict:
    """Per row and method: mean and max wall time per object [s], and the acceptance rate."""
    out: dict = {}
    for g in records:
        out.setdefault(g["row"], {}).setdefault(g["method"], []).append((g["time_s"], g["accepted"]))
    return {row: {m: {"time_s_mean": float(np.mean([t for t, _ in v])), "time_s_max": float(np.max([t for t, _ in v])),
                      "accepted_rate": float(np.mean([a for _, a in v])), "objects": len(v)}
                  for m, v in methods.items()} for row, methods in out.items()}


def run_transfer(cfg: Config, ws: Workspace, trace, progress: bool = True) -> dict:
    """Every row's test objects through every method -> artifacts/transfer/grasps.json."""
    tc = cfg.transfer
    index = read_index(ws)
    models = load_models(ws, {r.surface for r in tc.rows.values()}, tc.candidates.size_quantile)
    surf_pts = {s: model_surface_points(m, tc.fit.sphere_radius, tc.trace_surface_points) for s, m in models.items()}
    ndf = NdfRunner.load(ws, cfg.ndf.transfer)
    records, skipped = [], []
    for row, spec in tc.rows.items():
        if spec.surface not in models:
            skipped.append(row)
            continue
        sm = models[spec.surface]
        for i, name in enumerate(tqdm(row_objects(index, spec), desc=f"transfer {row}", disable=not progress)):
            rec = load_scan(ws.scan_file(name))
            entity = f"world/transfer/{row}/{name}"
            tracer = partial(FitTracer, trace, entity, sm, surface_A_units=surf_pts[spec.surface])
            seed = object_seed(tc.seed, f"{row}/{name}")
            results = transfer_all_methods(sm, rec, row_config(tc, spec), seed, cfg.sim.pregrasp_offset_m, tracer)
            if ndf.runs_row(row):
                results += ndf.transfer(ws, sm, name, rec.scan.points.astype(np.float64), rec.scan.T_W_O, seed,
                                        cfg.sim.pregrasp_offset_m)
            trace_object(trace, entity, rec, results, i)
            records += [grasp_record(row, name, rec, seed, r) for r in results]
    write_grasps(ws, records)
    return {"rows": timing_stats(records), "skipped_rows": skipped, "grasps": len(records)}
