"""Stage `scan`: every test object upright on the PyBullet table at a seeded random yaw,
dropped and settled, scanned from the fixed wrist-camera viewpoints (surfgrasp.sim.camera).

Output per object: artifacts/scans/<name>.npz with ``points`` (N, 3) float32 in W [m],
``K`` (V, 3, 3), ``T_W_Cam`` (V, 4, 4), ``image_size`` (2,) = (width, height),
``T_W_O`` (4, 4) the settled true pose (evaluation only) and ``yaw`` (the commanded yaw, rad).
"""

from __future__ import annotations

import logging
import shutil

import numpy as np
from tqdm import tqdm

from surfgrasp.artifacts import ScanRecord, Workspace, object_seed, read_index, save_scan
from surfgrasp.objects.io import read_object
from surfgrasp.sim.camera import scan_object
from surfgrasp.sim.config import ScanConfig, SimConfig
from surfgrasp.tracking.trace import TRACE_SPACING_M

log = logging.getLogger(__name__)



def test_names(ws: Workspace) -> list[str]:
    return [e["name"] for e in read_index(ws) if e["split"] == "test"]


def scan_one(ws: Workspace, name: str, sim_cfg: SimConfig, scan_cfg: ScanConfig, seed: int) -> ScanRecord:
    """Scan one test object at a yaw drawn from its seed (uniform in [0, 2 pi))."""
    s = object_seed(seed, name)
    yaw = float(np.random.default_rng(s).uniform(0.0, 2 * np.pi))
    obj = read_object(ws.object_dir(name))
    return ScanRecord(scan_object(obj, yaw, sim_cfg, scan_cfg, seed=s), yaw)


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


def scan_objects(sim_cfg: SimConfig, scan_cfg: ScanConfig, seed: int, ws: Workspace, trace,
                 progress: bool = True) -> dict:
    """Scan every test object into artifacts/scans (rewritten completely)."""
    names = test_names(ws)
    if ws.scans_dir.exists():
        shutil.rmtree(ws.scans_dir)
    ws.scans_dir.mkdir(parents=True)
    counts = {}
    for i, name in enumerate(tqdm(names, desc="scan", disable=not progress)):
        rec = scan_one(ws, name, sim_cfg, scan_cfg, seed)
        save_scan(ws.scan_file(name), rec)
        trace_scan(trace, ws, name, rec, i)
        counts[name] = len(rec.scan.points)
        if counts[name] == 0:
            log.warning("scan: %s gave an empty cloud", name)
    n = np.array(list(counts.values()) or [0])
    return {"objects": len(names), "points_mean": float(n.mean()), "points_min": int(n.min()),
            "points_per_object": counts}
