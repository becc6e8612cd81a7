"""`surfgrasp transfer`: the demonstrated grasp onto a point cloud or a mesh, as JSON.

surfgrasp transfer --cloud scan.ply --surface handle --out grasp.json
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from surfgrasp import io
from surfgrasp.cli.common import (
    CliError,
    ExitCode,
    Project,
    add_row_option,
    best_grasp,
    check_models_dir,
    check_output,
    device_arg,
    int_in,
    load_models,
    one_line,
    project_config,
    scale_arg,
    seed_arg,
    surface_arg,
    surfaces_for,
    with_row,
)
from surfgrasp.cli.inputs import check_depth_image, check_mesh, check_scan, load_mesh_file, read_user_cloud
from surfgrasp.config.inputs import InputLimits
from surfgrasp.threads import limit_threads


def add_transfer(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "transfer",
        help="transfer the demonstrated grasp onto a point cloud or mesh",
        description="Fit the trained surface model(s) to a cloud and print the grasp as JSON.",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--cloud", type=Path, help="point cloud (PLY, PCD or NPY; metres, world frame, z up)")
    src.add_argument(
        "--mesh", type=Path, help="mesh (metres unless --scale): placed upright on the table and scanned"
    )
    src.add_argument(
        "--scene",
        type=Path,
        help="raw tabletop cloud (PLY, PCD or NPY; world frame, z roughly up): "
        "the table plane is removed and one object is taken (the largest, or the one --near)",
    )
    src.add_argument("--depth", type=Path, help="depth PNG of a tabletop scene (needs --intrinsics)")
    p.add_argument(
        "--intrinsics",
        type=Path,
        default=None,
        help="JSON with fx, fy, cx, cy [, depth_scale units per metre, default 1000] (--depth)",
    )
    p.add_argument(
        "--T-world-camera",
        dest="T_world_camera",
        type=Path,
        default=None,
        help='JSON {"T_world_camera": 4x4 row-major} (--depth; default: the camera frame)',
    )
    p.add_argument(
        "--near",
        default=None,
        help="x,y,z in metres: take the scene's object nearest this point (--scene, --depth)",
    )
    p.add_argument("--scale", type=scale_arg, default=None, help="metres per mesh unit (--mesh only)")
    p.add_argument(
        "--surface",
        type=surface_arg,
        default="auto",
        help="handle, rim, cylinder or auto (best fit of all models)",
    )
    p.add_argument(
        "--models", type=Path, default=None, help="folder of surface models (default artifacts/models)"
    )
    p.add_argument("--out", type=Path, default=None, help="write the JSON here too")
    p.add_argument("--trace", type=Path, default=None, help="write a Rerun trace (.rrd)")
    p.add_argument(
        "--max-points",
        type=int_in("a point count", 1),
        default=None,
        help="reject larger clouds (default: config transfer.max_points)",
    )
    p.add_argument("--device", type=device_arg, default="cpu", help="cpu, cuda, cuda:N or mps")
    p.add_argument("--seed", type=seed_arg, default=None, help="fitting seed (default: config)")
    p.add_argument(
        "--steps",
        type=int_in("fitting steps", 1),
        default=None,
        help="fitting steps (default: config transfer.fit.steps)",
    )
    add_row_option(p)
    p.set_defaults(handler=run_transfer_cmd)
    return p


def mesh_cloud(file: Path, scale: float | None, project: Project, max_points: int, seed: int) -> np.ndarray:
    """Scan a checked mesh placed upright at yaw 0 with the pipeline's cameras (world = mesh frame)."""
    from surfgrasp.sim.camera import scan_object

    obj = load_mesh_file(file, scale)
    points = scan_object(obj, 0.0, project.sim, project.scan, seed).points
    return check_scan(points, file, 0.0, max_points, float(obj.size["height_m"]))


def _check_scene_options(args: argparse.Namespace) -> None:
    if args.depth is None and (args.intrinsics is not None or args.T_world_camera is not None):
        raise CliError("--intrinsics and --T-world-camera apply to --depth only")
    if args.depth is not None and args.intrinsics is None:
        raise CliError(f"--depth {args.depth}: needs --intrinsics (a JSON with fx, fy, cx, cy)")
    if args.near is not None and args.scene is None and args.depth is None:
        raise CliError("--near applies to --scene and --depth only")


def scene_object(args: argparse.Namespace, cfg, max_points: int, lim: InputLimits):
    """The scene's object (surfgrasp/perception/scene.py); its points are checked like a cloud,
    a depth image's size against ``lim`` before it is decoded."""
    from surfgrasp.perception.scene import SceneError, scene_object_from_files
    from surfgrasp.transfer.cloud import CloudError, check_cloud

    if args.depth is not None:
        check_depth_image(args.depth, lim)
    try:
        seg = scene_object_from_files(
            scene=args.scene,
            depth=args.depth,
            intrinsics=args.intrinsics,
            T_world_camera=args.T_world_camera,
            near=args.near,
            cfg=cfg,
            max_points=max_points,
        )
        check_cloud(seg.points_P, max_points, f"{args.scene or args.depth}: the chosen object")
    except (SceneError, CloudError) as err:
        raise CliError(one_line(str(err))) from err
    return seg


def run_transfer_cmd(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    if args.scale is not None and args.mesh is None:
        raise CliError("--scale applies to --mesh only; a --cloud must be in metres")
    project = project_config()
    tcfg, surface = with_row(project.transfer, args.row, args.surface, project.root)
    surfaces = surfaces_for(surface)
    _check_scene_options(args)
    inputs = (args.cloud, args.mesh, args.scene, args.depth)
    check_output(args.out, "--out", inputs)
    check_output(args.trace, "--trace", inputs)
    models_dir = args.models or project.models_dir
    check_models_dir(models_dir)  # before scanning a mesh, which takes seconds
    limit_threads()  # one torch/BLAS thread: the fit gains nothing from more (surfgrasp/threads.py)
    max_points = args.max_points or tcfg.max_points
    mesh, scene = None, None
    if args.cloud is not None:
        cloud = read_user_cloud(args.cloud, max_points, project.inputs)
    elif args.scene is not None or args.depth is not None:
        scene = scene_object(args, tcfg.scene, max_points, project.inputs)  # before loading the models
        cloud = scene.points_P
    else:
        mesh = check_mesh(args.mesh, args.scale, project.inputs)  # before loading the models
    models = load_models(models_dir, surfaces, project.root, surface == "auto", tcfg.candidates.size_quantile)
    seed = tcfg.seed if args.seed is None else args.seed
    if mesh is not None:
        cloud = mesh_cloud(mesh, args.scale, project, max_points, seed)
    if args.steps is not None:
        tcfg = replace(tcfg, fit=replace(tcfg.fit, steps=args.steps))
    best, picked = best_grasp(project, models, cloud, tcfg, surface, args.row, seed, args.device)
    if scene is not None:  # the object was fitted in the table frame P: back into the world
        best = replace(
            best,
            T_world_grasp=scene.to_world(best.T_world_grasp),
            T_world_pregrasp=scene.to_world(best.T_world_pregrasp),
        )
        cloud = scene.points_W
    out = {
        "T_world_grasp": np.round(best.T_world_grasp, 8).tolist(),
        "T_world_pregrasp": np.round(best.T_world_pregrasp, 8).tolist(),
        "opening_m": float(best.opening_m),
        "fit_error": float(best.fit_error),
        "surface": best.surface,
        "accepted": bool(best.accepted),
        **picked,
        "time_s": float(time.perf_counter() - t0),
    }
    if scene is not None:
        out["scene"] = scene.summary()
    text = json.dumps(out, indent=2)
    print(text)
    if args.out:
        io.write_text(args.out, text + "\n")
    if args.trace:
        from surfgrasp.tracking.trace import Trace

        with Trace(args.trace, "surfgrasp_cli_transfer") as tr:
            tr.points("world/cloud", cloud, radius=0.001, static=True)
            tr.frame("world/grasp", best.T_world_grasp, static=True, label=best.surface)
            tr.frame("world/pregrasp", best.T_world_pregrasp, length=0.02, static=True, label="pre-grasp")
    return ExitCode.OK if best.accepted else ExitCode.REJECTED
