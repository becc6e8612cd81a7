"""`surfgrasp lift` and `surfgrasp try`: one object through the simulator, from the shell.

    surfgrasp lift --mesh my_mug.obj --grasp grasp.json
    surfgrasp try --mesh my_mug.obj --surface auto --yaw 30 --trace try.rrd

Meshes are placed as `surfgrasp transfer --mesh` places them (upright, footprint centred
at the table origin), so the JSON `transfer --mesh` writes is a valid `--grasp`.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from surfgrasp.cli import (SUBCOMMANDS, CliError, _load_models, _project_config, _surfaces, add_row_option,
                           load_user_mesh, with_row)


def _read_grasp(path: Path) -> tuple[np.ndarray, float]:
    if not path.is_file():
        raise CliError(f"{path}: no such grasp file")
    try:
        data = json.loads(path.read_text())
        T = np.asarray(data["T_world_grasp"], dtype=float)
        opening = float(data["opening_m"])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise CliError(f"{path}: not a grasp JSON with T_world_grasp (4x4) and opening_m ({err})") from err
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise CliError(f"{path}: T_world_grasp must be a finite 4x4 matrix, got shape {T.shape}")
    return T, opening


def _lift_json(result) -> dict:
    return {"success": bool(result.success), "post_grasp_motion_cm": float(result.post_grasp_motion_cm),
            "failure": result.failure, "lifted_height_m": float(result.lifted_height_m)}


def add_lift(sub) -> None:
    p = sub.add_parser("lift", help="lift-test one grasp of a mesh in PyBullet",
                       description="Place the mesh upright at yaw 0, execute the grasp, print success and motion.")
    p.add_argument("--mesh", type=Path, required=True, help="mesh file (metres unless --scale)")
    p.add_argument("--grasp", type=Path, required=True, help="JSON as `surfgrasp transfer` writes it")
    p.add_argument("--scale", type=float, default=None, help="metres per mesh unit")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(handler=run_lift_cmd)


def run_lift_cmd(args) -> int:
    from surfgrasp.sim.lift import run_lift_trial

    T_W_G, opening = _read_grasp(args.grasp)
    obj = load_user_mesh(args.mesh, args.scale)
    _, _, sim_cfg, _ = _project_config()
    start = time.perf_counter()
    result = run_lift_trial(obj, opening, T_W_G=T_W_G, yaw_rad=0.0, sim_cfg=sim_cfg, seed=args.seed)
    print(json.dumps({**_lift_json(result), "time_s": time.perf_counter() - start}))
    return 0


def add_try(sub) -> None:
    p = sub.add_parser("try", help="scan a mesh, transfer a grasp with the trained models, lift it",
                       description="The whole method on one object: scan, transfer, PyBullet lift test.")
    p.add_argument("--mesh", type=Path, required=True, help="mesh file (metres unless --scale)")
    p.add_argument("--surface", default="auto", help="handle, rim, cylinder or auto (best fit)")
    p.add_argument("--yaw", type=float, default=0.0, help="yaw of the object on the table (degrees)")
    p.add_argument("--scale", type=float, default=None, help="metres per mesh unit")
    p.add_argument("--seed", type=int, default=0, help="scan noise and fitting seed")
    p.add_argument("--models", type=Path, default=None, help="folder of surface models (default artifacts/models)")
    p.add_argument("--trace", type=Path, default=None, help="write a Rerun trace (.rrd) of scan, grasp and lift")
    p.add_argument("--device", default="cpu")
    add_row_option(p)
    p.set_defaults(handler=run_try_cmd)


def run_try_cmd(args) -> int:
    import torch

    from surfgrasp.geometry.transforms import invert_T
    from surfgrasp.sim.camera import scan_object
    from surfgrasp.sim.lift import run_lift_trial
    from surfgrasp.transfer.ours import transfer_ours

    t0 = time.perf_counter()
    root, tcfg, sim_cfg, scan_cfg = _project_config()
    tcfg, surface = with_row(tcfg, args.row, args.surface, root)
    surfaces = _surfaces(surface)
    models_dir = args.models or (root / "artifacts" / "models" if root else Path("artifacts/models"))
    models = _load_models(models_dir, surfaces, root, surface == "auto", tcfg.candidates.size_quantile)
    obj = load_user_mesh(args.mesh, args.scale)
    yaw = float(np.radians(args.yaw))
    scan = scan_object(obj, yaw, sim_cfg, scan_cfg, args.seed)
    t_scan = time.perf_counter()
    best = None
    for sm in models.values():
        res, _ = transfer_ours(sm, scan.points, tcfg, torch.Generator().manual_seed(args.seed),
                               sim_cfg.pregrasp_offset_m, device=args.device)
        if best is None or res.fit_error < best.fit_error:
            best = res
    t_transfer = time.perf_counter()
    T_O_G = invert_T(scan.T_W_O) @ best.T_world_grasp
    lift = run_lift_trial(obj, best.opening_m, T_O_G=T_O_G, yaw_rad=yaw, sim_cfg=sim_cfg, seed=args.seed,
                          record_every=24 if args.trace else 0)
    t_lift = time.perf_counter()
    out = {"surface": best.surface, "fit_error": float(best.fit_error), "accepted": bool(best.accepted),
           "T_world_grasp": np.round(best.T_world_grasp, 8).tolist(),
           "T_world_pregrasp": np.round(best.T_world_pregrasp, 8).tolist(), "opening_m": float(best.opening_m),
           **_lift_json(lift),
           "time_s": {"scan": t_scan - t0, "transfer": t_transfer - t_scan, "lift": t_lift - t_transfer,
                      "total": t_lift - t0}}
    print(json.dumps(out))
    if args.trace:
        _trace_try(args.trace, obj, scan.points, best, lift)
    return 0


def _trace_try(path: Path, obj, cloud: np.ndarray, best, lift) -> None:
    import trimesh

    from surfgrasp.tracking.trace import Trace

    with Trace(path, "surfgrasp_cli_try") as tr:
        tr.points("world/cloud", cloud, radius=0.001, static=True)
        tr.frame("world/grasp", best.T_world_grasp, static=True, label=best.surface)
        tr.points("world/object/surface", trimesh.sample.sample_surface(obj.mesh, 800, seed=0)[0], static=True)
        for t, T_W_O, T_W_hand in lift.trajectory:
            tr.time("sim_time", t)
            tr.pose("world/object", np.asarray(T_W_O))
            tr.pose("world/hand", np.asarray(T_W_hand))
        tr.frame("world/hand/axes", np.eye(4), length=0.04, static=True)


SUBCOMMANDS.extend([add_lift, add_try])
