"""`surfgrasp lift` and `surfgrasp try`: one object through the simulator, from the shell.

    surfgrasp lift --mesh my_mug.obj --grasp grasp.json
    surfgrasp try --mesh my_mug.obj --surface auto --yaw 30 --trace try.rrd

Meshes are placed as `surfgrasp transfer --mesh` places them (upright, footprint centred
at the table origin), so the JSON `transfer --mesh` writes is a valid `--grasp`.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from surfgrasp.cli.common import (
    ExitCode,
    add_row_option,
    best_grasp,
    check_models_dir,
    check_output,
    device_arg,
    finite_float,
    int_in,
    load_models,
    project_config,
    scale_arg,
    seed_arg,
    surface_arg,
    surfaces_for,
    with_row,
)
from surfgrasp.cli.inputs import check_mesh, check_scan, load_mesh_file, read_grasp
from surfgrasp.threads import limit_threads


def _lift_json(result: Any) -> dict:
    return {
        "success": bool(result.success),
        "post_grasp_motion_cm": float(result.post_grasp_motion_cm),
        "failure": result.failure,
        "lifted_height_m": float(result.lifted_height_m),
        # the trial's drawn physics and the transport (sim.materials, object_friction, transport_*)
        "mass_kg": float(result.mass_kg),
        "friction": float(result.lateral_friction),
        "transport_slip_cm": result.transport_slip_cm,
        "transport_swing_deg": result.transport_swing_deg,
    }


def add_lift(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "lift",
        help="lift-test one grasp of a mesh in PyBullet",
        description="Place the mesh upright at yaw 0, execute the grasp, print success and motion.",
    )
    p.add_argument("--mesh", type=Path, required=True, help="mesh file (metres unless --scale)")
    p.add_argument("--grasp", type=Path, required=True, help="JSON as `surfgrasp transfer` writes it")
    p.add_argument("--scale", type=scale_arg, default=None, help="metres per mesh unit")
    p.add_argument("--seed", type=seed_arg, default=0)
    p.set_defaults(handler=run_lift_cmd)
    return p


def run_lift_cmd(args: argparse.Namespace) -> int:
    from surfgrasp.sim.gripper import MAX_OPENING_M
    from surfgrasp.sim.lift import run_lift_trial

    project = project_config()
    T_W_G, opening = read_grasp(args.grasp, MAX_OPENING_M)
    obj = load_mesh_file(check_mesh(args.mesh, args.scale, project.inputs), args.scale)
    start = time.perf_counter()
    result = run_lift_trial(obj, opening, T_W_G=T_W_G, yaw_rad=0.0, sim_cfg=project.sim, seed=args.seed)
    print(json.dumps({**_lift_json(result), "time_s": time.perf_counter() - start}))
    return ExitCode.OK if result.success else ExitCode.REJECTED


def add_try(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "try",
        help="scan a mesh, transfer a grasp with the trained models, lift it",
        description="The whole method on one object: scan, transfer, PyBullet lift test.",
    )
    p.add_argument("--mesh", type=Path, required=True, help="mesh file (metres unless --scale)")
    p.add_argument(
        "--surface", type=surface_arg, default="auto", help="handle, rim, cylinder or auto (best fit)"
    )
    p.add_argument(
        "--yaw",
        type=finite_float("the yaw in degrees"),
        default=0.0,
        help="yaw of the object on the table (degrees)",
    )
    p.add_argument("--scale", type=scale_arg, default=None, help="metres per mesh unit")
    p.add_argument("--seed", type=seed_arg, default=0, help="scan noise and fitting seed")
    p.add_argument(
        "--models", type=Path, default=None, help="folder of surface models (default artifacts/models)"
    )
    p.add_argument(
        "--steps",
        type=int_in("fitting steps", 1),
        default=None,
        help="fitting steps (default: config transfer.fit.steps)",
    )
    p.add_argument(
        "--trace", type=Path, default=None, help="write a Rerun trace (.rrd) of scan, grasp and lift"
    )
    p.add_argument("--device", type=device_arg, default="cpu", help="cpu, cuda, cuda:N or mps")
    add_row_option(p)
    p.set_defaults(handler=run_try_cmd)
    return p


def run_try_cmd(args: argparse.Namespace) -> int:
    from surfgrasp.geometry.transforms import invert_T
    from surfgrasp.sim.camera import scan_object
    from surfgrasp.sim.lift import run_lift_trial

    t0 = time.perf_counter()
    project = project_config()
    tcfg, surface = with_row(project.transfer, args.row, args.surface, project.root)
    if args.steps is not None:
        tcfg = replace(tcfg, fit=replace(tcfg.fit, steps=args.steps))
    surfaces = surfaces_for(surface)
    check_output(args.trace, "--trace", (args.mesh,))
    models_dir = args.models or project.models_dir
    check_models_dir(models_dir)
    limit_threads()  # one torch/BLAS thread: the fit gains nothing from more (surfgrasp/threads.py)
    mesh = check_mesh(args.mesh, args.scale, project.inputs)
    models = load_models(models_dir, surfaces, project.root, surface == "auto", tcfg.candidates.size_quantile)
    obj = load_mesh_file(mesh, args.scale)
    yaw = float(np.radians(args.yaw))
    scan = scan_object(obj, yaw, project.sim, project.scan, args.seed)
    check_scan(scan.points, mesh, args.yaw, tcfg.max_points, float(obj.size["height_m"]))
    cloud = scan.points
    t_scan = time.perf_counter()
    best, picked = best_grasp(project, models, cloud, tcfg, surface, args.row, args.seed, args.device)
    t_transfer = time.perf_counter()
    T_O_G = invert_T(scan.T_W_O) @ best.T_world_grasp
    lift = run_lift_trial(
        obj,
        best.opening_m,
        T_O_G=T_O_G,
        yaw_rad=yaw,
        sim_cfg=project.sim,
        seed=args.seed,
        record_every=24 if args.trace else 0,
    )
    t_lift = time.perf_counter()
    out = {
        "surface": best.surface,
        "fit_error": float(best.fit_error),
        "accepted": bool(best.accepted),
        **picked,
        "T_world_grasp": np.round(best.T_world_grasp, 8).tolist(),
        "T_world_pregrasp": np.round(best.T_world_pregrasp, 8).tolist(),
        "opening_m": float(best.opening_m),
        **_lift_json(lift),
        "import": obj.import_report,  # repairs, face/body counts, collision parts, seconds per step
        "time_s": {
            "scan": t_scan - t0,
            "transfer": t_transfer - t_scan,
            "lift": t_lift - t_transfer,
            "total": t_lift - t0,
        },
    }
    print(json.dumps(out))
    if args.trace:
        _trace_try(args.trace, obj, cloud, best, lift)
    return ExitCode.OK if best.accepted and lift.success else ExitCode.REJECTED


def _trace_try(path: Path, obj: Any, cloud: np.ndarray, best: Any, lift: Any) -> None:
    import trimesh

    from surfgrasp.tracking.trace import Trace

    with Trace(path, "surfgrasp_cli_try") as tr:
        tr.points("world/cloud", cloud, radius=0.001, static=True)
        tr.frame("world/grasp", best.T_world_grasp, static=True, label=best.surface)
        tr.points(
            "world/object/surface", trimesh.sample.sample_surface(obj.mesh, 800, seed=0)[0], static=True
        )
        for t, T_W_O, T_W_hand in lift.trajectory:
            tr.time("sim_time", t)
            tr.pose("world/object", np.asarray(T_W_O))
            tr.pose("world/hand", np.asarray(T_W_hand))
        tr.frame("world/hand/axes", np.eye(4), length=0.04, static=True)
