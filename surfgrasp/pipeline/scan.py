"""Stage `scan`: every val and test object upright on the PyBullet table at ``scan_yaws``
seeded random yaws, dropped and settled, scanned from the fixed wrist-camera viewpoints
(surfgrasp.sim.camera).

Output per object and yaw k: artifacts/scans/<name>__yaw<k>.npz with ``points`` (N, 3) float32 in W [m],
``K`` (V, 3, 3), ``T_W_Cam`` (V, 4, 4), ``image_size`` (2,) = (width, height),
``T_W_O`` (4, 4) the settled true pose (evaluation only) and ``yaw`` (the commanded yaw, rad).
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import shutil
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np
from tqdm import tqdm

from surfgrasp.artifacts import (
    ScanRecord,
    Workspace,
    object_seed,
    read_index,
    save_scan,
)
from surfgrasp.objects.io import read_object
from surfgrasp.sim.camera import ScanSegmentationError, scan_object
from surfgrasp.sim.config import ScanConfig, Segmentation, SimConfig
from surfgrasp.tracking.trace import TRACE_SPACING_M

log = logging.getLogger(__name__)

SCANNED_SPLITS = ("val", "test")


def scanned_names(ws: Workspace, splits: tuple[str, ...] = SCANNED_SPLITS) -> list[str]:
    """The objects the scan stage scans: val (stage `tune`) and test (Tables 2, 3)."""
    return [e["name"] for e in read_index(ws) if e["split"] in splits]


def yaw_seed(base_seed: int, name: str, yaw_index: int) -> int:
    """Seed of one object's ``yaw_index``-th scan (yaw and depth noise)."""
    return object_seed(base_seed, name if yaw_index == 0 else f"{name}/yaw{yaw_index}")


def scan_one(
    ws: Workspace, name: str, sim_cfg: SimConfig, scan_cfg: ScanConfig, seed: int, yaw_index: int = 0
) -> ScanRecord:
    """Scan one object at a yaw drawn from its seed and yaw index (uniform in [0, 2 pi)).
    A scan whose scene segmentation finds no object is logged and kept with an empty cloud
    (the views and true pose recorded), as a scan that sees nothing: one object's failure
    does not stop the stage."""
    s = yaw_seed(seed, name, yaw_index)
    yaw = float(np.random.default_rng(s).uniform(0.0, 2 * np.pi))
    obj = read_object(ws.object_dir(name))
    try:
        return ScanRecord(scan_object(obj, yaw, sim_cfg, scan_cfg, seed=s), yaw)
    except ScanSegmentationError as err:
        log.warning("scan: %s at yaw %d: %s", name, yaw_index, err)
        return ScanRecord(err.scan, yaw)


def trace_scan(trace, ws: Workspace, name: str, rec: ScanRecord, i: int) -> None:
    """The object's mesh at its true pose, the camera frames and the merged cloud."""
    import trimesh

    offset = np.eye(4)
    offset[0, 3] = TRACE_SPACING_M * i
    root = f"world/scans/{name}"
    trace.pose(root, offset, static=True)
    mesh = trimesh.load(ws.mesh_file(name), force="mesh", process=False)
    trace.pose(f"{root}/object", rec.scan.T_W_O, static=True)
    trace.mesh(f"{root}/object/mesh", mesh.vertices, mesh.faces)
    for v, T in enumerate(rec.scan.T_W_Cam):
        trace.frame(f"{root}/cameras/{v}", T, length=0.04, static=True, label=f"cam {v}")
    trace.points(f"{root}/cloud", rec.scan.points, radius=0.0012, static=True)


def ideal_sensing(scan_cfg: ScanConfig) -> ScanConfig:
    """The sensing ablation's camera: the simulator's segmentation mask, exact depth."""
    return replace(scan_cfg, segmentation=Segmentation.mask, depth_noise=False)


def _scan_job(
    root: str, sim_cfg: SimConfig, scan_cfg: ScanConfig, seed: int, job: tuple[str, int, bool]
) -> ScanRecord:
    """One scan in a worker process (module-level: pickled by the pool); ``job``: the
    object, the yaw index and whether it is the ideal-sensing scan."""
    name, k, ideal = job
    cam = ideal_sensing(scan_cfg) if ideal else scan_cfg
    return scan_one(Workspace(Path(root)), name, sim_cfg, cam, seed, k)


def scan_objects(
    sim_cfg: SimConfig,
    scan_cfg: ScanConfig,
    seed: int,
    ws: Workspace,
    trace,
    yaws: int = 1,
    progress: bool = True,
    processes: int = 1,
) -> dict:
    """Scan every val and test object at ``yaws`` yaws into artifacts/scans (rewritten
    completely; the first yaw of each object goes into the trace), and every test object's
    first yaw once more with ideal sensing (:func:`ideal_sensing`: the ablation
    ``ours-ideal-sensing`` of stage transfer). ``processes`` > 1 scans on that many spawned
    workers; each scan is seeded on its own, so the files are the same."""
    if yaws < 1:
        raise ValueError(f"sim.scan_yaws must be at least 1, got {yaws}")
    names = scanned_names(ws)
    if ws.scans_dir.exists():
        shutil.rmtree(ws.scans_dir)
    ws.scans_dir.mkdir(parents=True)
    counts = {}
    tests = set(scanned_names(ws, ("test",)))
    jobs = [(name, k, False) for name in names for k in range(yaws)]
    jobs += [(name, 0, True) for name in names if name in tests]
    run = partial(_scan_job, str(ws.root), sim_cfg, scan_cfg, seed)
    pool = (
        mp.get_context("spawn").Pool(min(processes, len(jobs))) if processes > 1 and len(jobs) > 1 else None
    )
    try:
        records = pool.imap(run, jobs, chunksize=4) if pool is not None else map(run, jobs)
        for (name, k, ideal), rec in tqdm(
            zip(jobs, records), total=len(jobs), desc="scan", disable=not progress
        ):
            if ideal:
                save_scan(ws.ideal_scan_file(name), rec)
                continue
            save_scan(ws.scan_file(name, k), rec)
            if k == 0:
                trace_scan(trace, ws, name, rec, len(counts))
            counts[f"{name}/{k}"] = len(rec.scan.points)
            if counts[f"{name}/{k}"] == 0:
                log.warning("scan: %s at yaw %d gave an empty cloud", name, k)
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()
    n = np.array(list(counts.values()) or [0])
    return {
        "objects": len(names),
        "yaws_per_object": yaws,
        "scans": len(counts),
        "ideal_sensing_scans": len(jobs) - len(counts),
        "points_mean": float(n.mean()),
        "points_min": int(n.min()),
        "points_per_scan": counts,
    }
