"""`surfgrasp` command line. Each subcommand registers itself with one ``add_<name>`` function
in ``SUBCOMMANDS``; its handler takes the parsed args and returns the exit status.

    surfgrasp transfer --cloud scan.ply --surface handle --out grasp.json
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

log = logging.getLogger("surfgrasp")


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _project_config():
    """The project's transfer and sim config (params.yaml), or library defaults outside one."""
    from surfgrasp.artifacts import find_root
    from surfgrasp.config.compose import load_params

    for start in (Path.cwd(), Path(__file__).resolve().parent):
        try:
            root = find_root(start)
        except FileNotFoundError:
            continue
        if (root / "params.yaml").is_file():
            cfg = load_params(root / "params.yaml")
            return root, cfg.transfer, cfg.sim, cfg.sim.scan
    from surfgrasp.sim.config import ScanConfig, SimConfig
    from surfgrasp.transfer.config import TransferConfig

    return None, TransferConfig(seed=0), SimConfig(), ScanConfig()


# -- transfer ---------------------------------------------------------------------------
def add_transfer(sub) -> None:
    p = sub.add_parser("transfer", help="transfer the demonstrated grasp onto a point cloud or mesh",
                       description="Fit the trained surface model(s) to a cloud and print the grasp as JSON.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--cloud", type=Path, help="point cloud (PLY, PCD or NPY; metres, world frame, z up)")
    src.add_argument("--mesh", type=Path, help="mesh (metres): placed upright on the table and scanned")
    p.add_argument("--surface", default="auto", help="handle, rim, cylinder or auto (best fit of all models)")
    p.add_argument("--models", type=Path, default=None, help="folder of surface models (default artifacts/models)")
    p.add_argument("--out", type=Path, default=None, help="write the JSON here too")
    p.add_argument("--trace", type=Path, default=None, help="write a Rerun trace (.rrd)")
    p.add_argument("--max-points", type=int, default=None, help="reject larger clouds (default: config)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--seed", type=int, default=None, help="fitting seed (default: config)")
    p.add_argument("--steps", type=int, default=None, help="fitting steps (default: config transfer.fit.steps)")
    add_row_option(p)
    p.set_defaults(handler=run_transfer_cmd)


def add_row_option(p) -> None:
    p.add_argument("--row", default=None,
                   help="fit with a Table 3 row's settings (transfer.rows: candidate pattern, fit), e.g. "
                        "headphones-rim; with --surface auto, also its surface")


def with_row(tcfg, row: str | None, surface: str):
    """(transfer config, surface argument) for ``--row``: the row's pattern and fitting
    settings, and its surface where the surface is left to ``auto``."""
    from surfgrasp.transfer.config import row_config

    if row is None:
        return tcfg, surface
    if row not in tcfg.rows:
        raise CliError(f"unknown row '{row}': choose one of {', '.join(tcfg.rows) or '(none configured)'}")
    spec = tcfg.rows[row]
    return row_config(tcfg, spec), spec.surface if surface == "auto" else surface


def _surfaces(arg: str) -> list[str]:
    from surfgrasp.artifacts import SURFACES

    if arg == "auto":
        return list(SURFACES)
    if arg not in SURFACES:
        raise CliError(f"unknown surface '{arg}': choose one of {', '.join(SURFACES)} or auto")
    return [arg]


def _load_models(models_dir: Path, surfaces: list[str], root: Path | None, auto: bool, quantile: float):
    from surfgrasp.artifacts import Workspace
    from surfgrasp.transfer.surface_model import ModelMissingError, load_surface_model

    if not models_dir.is_dir():
        raise CliError(f"{models_dir}: model directory not found (train models with `dvc repro` or pass --models)")
    out = {}
    for s in surfaces:
        try:
            out[s] = load_surface_model(Workspace(root) if root else None, s, quantile=quantile,
                                        models_dir=models_dir)
        except ModelMissingError as err:
            if auto:
                continue
            raise CliError(str(err)) from err
    if not out:
        raise CliError(f"{models_dir}: no trained surface model among {', '.join(surfaces)}")
    return out


def load_user_mesh(path: Path, scale: float | None = None):
    """A user's mesh as an ObjectModel placed like every test object: repaired if needed,
    upright, lowest point at z = 0, footprint centred at the origin, V-HACD collision parts."""
    from surfgrasp.objects.external import load_external

    try:
        return load_external(path, scale=scale)
    except (FileNotFoundError, ValueError) as err:
        raise CliError(str(err)) from err


def _mesh_cloud(path: Path, sim_cfg, scan_cfg, seed: int) -> np.ndarray:
    """Scan a mesh placed upright at yaw 0 with the pipeline's cameras (world = mesh frame)."""
    from surfgrasp.sim.camera import scan_object

    return scan_object(load_user_mesh(path), 0.0, sim_cfg, scan_cfg, seed).points


def _input_cloud(args, tcfg, sim_cfg, scan_cfg) -> np.ndarray:
    from surfgrasp.transfer.cloud import CloudError, check_cloud, read_cloud

    max_points = args.max_points or tcfg.max_points
    try:
        pts = read_cloud(args.cloud) if args.cloud else _mesh_cloud(args.mesh, sim_cfg, scan_cfg, tcfg.seed)
        return check_cloud(pts, max_points, str(args.cloud or args.mesh))
    except CloudError as err:
        raise CliError(str(err)) from err


def run_transfer_cmd(args) -> int:
    import torch

    from surfgrasp.tracking.trace import Trace
    from surfgrasp.transfer.ours import transfer_ours

    t0 = time.perf_counter()
    root, tcfg, sim_cfg, scan_cfg = _project_config()
    tcfg, surface = with_row(tcfg, args.row, args.surface)
    surfaces = _surfaces(surface)
    models_dir = args.models or (root / "artifacts" / "models" if root else Path("artifacts/models"))
    if not models_dir.is_dir():  # before scanning a mesh, which takes seconds
        raise CliError(f"{models_dir}: model directory not found (train models with `dvc repro` or pass --models)")
    cloud = _input_cloud(args, tcfg, sim_cfg, scan_cfg)
    models = _load_models(models_dir, surfaces, root, surface == "auto", tcfg.candidates.size_quantile)
    seed = tcfg.seed if args.seed is None else args.seed
    if args.steps is not None:
        from dataclasses import replace

        tcfg = replace(tcfg, fit=replace(tcfg.fit, steps=args.steps))
    best = None
    for s, sm in models.items():
        res, _ = transfer_ours(sm, cloud, tcfg, torch.Generator().manual_seed(seed), sim_cfg.pregrasp_offset_m,
                               device=args.device)
        log.info("surface %s: fit error %.4f", s, res.fit_error)
        if best is None or res.fit_error < best.fit_error:
            best = res
    out = {"T_world_grasp": np.round(best.T_world_grasp, 8).tolist(),
           "T_world_pregrasp": np.round(best.T_world_pregrasp, 8).tolist(),
           "opening_m": float(best.opening_m), "fit_error": float(best.fit_error), "surface": best.surface,
           "accepted": bool(best.accepted), "time_s": float(time.perf_counter() - t0)}
    text = json.dumps(out, indent=2)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    if args.trace:
        with Trace(args.trace, "surfgrasp_cli_transfer") as tr:
            tr.points("world/cloud", cloud, radius=0.001, static=True)
            tr.frame("world/grasp", best.T_world_grasp, static=True, label=best.surface)
            tr.frame("world/pregrasp", best.T_world_pregrasp, length=0.02, static=True, label="pre-grasp")
    return 0 if best.accepted else 1


# -- registry -----------------------------------------------------------------------------
SUBCOMMANDS: list[Callable] = [add_transfer]  # cli_sim appends lift and try


def add_sweep(sub) -> None:
    # Only for --help: `surfgrasp sweep ...` goes to Hydra before argparse sees it (main).
    sub.add_parser("sweep", add_help=False, help="Hydra multirun over the pipeline (docs/sweeps.md)",
                   description="surfgrasp sweep [-m] [hydra overrides]: see `surfgrasp sweep --help`.")


def _add_compare(sub) -> None:
    from surfgrasp.sweep.compare import add_compare

    add_compare(sub)


SUBCOMMANDS += [add_sweep, _add_compare]


def build_parser() -> argparse.ArgumentParser:
    import surfgrasp.cli_sim  # noqa: F401  (registers lift and try)

    parser = argparse.ArgumentParser(
        prog="surfgrasp", description="Grasp transfer with self-aligning local-surface models: one object, sweeps, runs.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    lead = next((i for i, a in enumerate(argv) if a not in ("-v", "--verbose")), len(argv))
    if argv[lead : lead + 1] == ["sweep"]:  # Hydra parses its own command line (-m, overrides, --cfg)
        from surfgrasp.sweep.app import main as sweep_main

        return sweep_main(argv[lead + 1 :])
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
    try:
        return args.handler(args)
    except CliError as err:
        print(f"surfgrasp {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
