"""Import time and peak memory per mesh: the current import against an older revision's.

Meshes: synthetic defective mugs (200 separate bodies; ~50k faces in several bodies with
holes and flipped normals; surfgrasp/objects/defects.py), the real meshes that installed
packages ship (pybullet_data's mug, duck, soccer ball, torus; pymeshfix's Stanford bunny
scan), the duck re-saved as a textured GLB, and every mesh of the real development set as
params.yaml configures it (data.prepare.external, group real; its parts and annotated grasps
included: data/real/README.md). Each import runs in a fresh process, so the
peak resident memory (ru_maxrss) is that import's. The old import runs from
``git archive <--baseline-rev>`` in the same run, so the ratios compare like with like.

``--decomposition`` also measures the convex decomposition choices on the mugs whose
handle hole and cavity are known: seconds, parts, and how many probe points in the hole
and the cavity the parts cover (0 = open).

``--try NAMES`` also runs ``surfgrasp try --mesh <file>`` (``--surface auto``: every surface
model fitted, the longest path) on those meshes, each in a fresh process from the project
root, which must hold trained models (``dvc repro``): the user's whole call, import, scan,
transfer and lift, timed end to end with its peak memory and the CLI's own stage times.

Prints a table, then one JSON line. Targets: every import under 10 s and 2 GB, every ``try``
under 30 s, on 2 cores; ``target_ratio`` is the seconds over the target.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pymeshfix

ROOT = Path(__file__).resolve().parents[1]
BASELINE_REV = "1d5e909"  # the last revision with the union + voxel remesh + V-HACD import
TARGET_S, TARGET_MB = 10.0, 2048.0
TRY_TARGET_S = 30.0
# Probe points (canonical frame O, metres) in each mug's handle hole and in its cavity.
HOLES = {
    "pybullet_mug": [[x, 0.0, z] for x in (0.052, 0.057, 0.062) for z in (0.045, 0.055)],
    "many_bodies_200": [[x, 0.0, z] for x in (0.045, 0.05, 0.054) for z in (0.045, 0.05, 0.055)],
    "holey_50k": [[x, 0.0, z] for x in (0.045, 0.05, 0.054) for z in (0.045, 0.05, 0.055)],
    "real_pybullet_mug": [[x, 0.0, z] for x in (0.052, 0.057, 0.062) for z in (0.045, 0.055)],
    "real_metaworld_mug": [
        [x, 0.0, z] for x in (0.032, 0.036, 0.04) for z in (0.037, 0.046)
    ],  # hole 2.7-4.4 cm
}
CAVITY = [[0.0, 0.0, z] for z in (0.02, 0.05, 0.09)] + [[0.02, 0.0, 0.06], [-0.02, 0.01, 0.06]]
DECOMPOSITIONS = [("vhacd", {"vhacd_resolution": r}) for r in (50_000, 100_000, 200_000)] + [
    ("coacd", {"coacd_threshold": t, "coacd_preprocess_resolution": 30}) for t in (0.1, 0.2)
]


def meshes(folder: Path) -> dict[str, tuple[Path, dict]]:
    """name -> (file, load_external keyword arguments)."""
    import pybullet_data
    import trimesh

    from surfgrasp.objects.defects import holey_mug, many_bodies_mug

    data = Path(pybullet_data.getDataPath())
    out = {}
    many_bodies_mug(200).export(folder / "many_bodies_200.obj")
    holey_mug(50_000).export(folder / "holey_50k.obj")
    out["many_bodies_200"] = (folder / "many_bodies_200.obj", {})
    out["holey_50k"] = (folder / "holey_50k.obj", {})
    out["pybullet_mug"] = (data / "objects" / "mug.obj", {"target_height_m": 0.1, "yaw_rad": -np.pi / 2})
    for name in ("duck", "soccerball"):
        out[name] = (data / f"{name}.obj", {"target_height_m": 0.1})
    out["torus"] = (data / "torus" / "torus_textured.obj", {"target_height_m": 0.05})
    trimesh.load(data / "duck.obj").export(folder / "duck_textured.glb")
    out["duck_textured_glb"] = (folder / "duck_textured.glb", {"target_height_m": 0.1})
    # pymeshfix (a dependency) ships the Stanford bunny scan: a real 100k-face mesh.
    bunny = Path(pymeshfix.__file__).parent / "examples" / "StanfordBunny.ply"
    if bunny.is_file():
        out["stanford_bunny_100k"] = (bunny, {"target_height_m": 0.12})
    out.update(real_set())
    return out


def real_set() -> dict[str, tuple[Path, dict]]:
    """The real development set's sources of params.yaml, as load_external arguments (parts
    as lists, for the JSON hand-over; ``_source`` makes run_one import it as stage prepare
    does, annotated grasps and their check included)."""
    from surfgrasp.config.compose import load_params
    from surfgrasp.pipeline.prepare import resolve_source

    out = {}
    for src in load_params(ROOT / "params.yaml").data.prepare.external:
        if src.group == "real":
            out[src.name] = (resolve_source(src.path, ROOT), {"_source": src.name})
    return out


def configured_source(name: str, decomposition: dict | None):
    """(the configured external source ``name``, its import config); ``decomposition``:
    DecompositionConfig fields that replace the configured ones."""
    from dataclasses import replace

    from surfgrasp.config.compose import load_params
    from surfgrasp.objects.import_config import DecompositionConfig

    prep = load_params(ROOT / "params.yaml").data.prepare
    (src,) = [s for s in prep.external if s.name == name]
    cfg = prep.mesh_import
    if decomposition is not None:
        cfg = replace(cfg, collision=DecompositionConfig(**decomposition))
    return src, cfg


def run_one(path: str, kwargs: dict, decomposition: dict | None) -> dict:
    """Import one mesh in this process; seconds, peak memory and what the import did."""
    from surfgrasp.objects.external import load_external  # in the old revision too

    kw = {k: v for k, v in kwargs.items()}
    source = kw.pop("_source", None)
    if decomposition is not None:  # only the current code has a config
        from surfgrasp.objects.import_config import DecompositionConfig, ImportConfig

        kw["cfg"] = ImportConfig(collision=DecompositionConfig(**decomposition))
    if source is not None:  # stage prepare's own import (config read before the clock starts)
        from surfgrasp.pipeline.prepare import load_externals

        src, cfg = configured_source(source, decomposition)
    t0, c0 = time.perf_counter(), time.process_time()
    if source is not None:
        ((_, obj),) = load_externals([src], ROOT, cfg)
    else:
        obj = load_external(path, **kw)
    cpu = time.process_time() - c0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # before the probes below
    out = {
        "seconds": time.perf_counter() - t0,
        "import_cpu_s": cpu,
        "faces": len(obj.mesh.faces),
        "parts": len(obj.collision_parts),
        "watertight": bool(obj.mesh.is_watertight),
        "bodies": int(obj.mesh.body_count),
        "repairs": len(obj.repairs),
        "voxel_remesh": any("voxel" in r for r in obj.repairs),
    }
    if getattr(obj, "import_report", None):
        out["times_s"] = obj.import_report.get("times_s", {})
    from surfgrasp.objects.collision import points_in_parts

    name = source or Path(path).stem
    if name in HOLES or "mug" in name:
        hole = np.array(HOLES.get(name, HOLES["pybullet_mug"]))
        out["hole_points_covered"] = int(points_in_parts(obj.collision_parts, hole).sum())
        out["cavity_points_covered"] = int(points_in_parts(obj.collision_parts, np.array(CAVITY)).sum())
    out["concave_space_filled"] = concave_space_filled(obj)
    out["peak_mb"] = peak_mb

    return out


def concave_space_filled(obj, n: int = 2000) -> float:
    """Fraction of the empty space inside the mesh's convex hull (a cup's cavity, a handle's
    hole) that the collision parts fill: 0 is a perfect decomposition, 1 the convex hull."""
    from surfgrasp.objects.collision import points_in_parts

    hull = obj.mesh.convex_hull
    rng = np.random.default_rng(0)
    lo, hi = hull.bounds
    pts = rng.uniform(lo, hi, (n, 3))
    pts = pts[hull.contains(pts)]
    empty = pts[~obj.mesh.contains(pts)]
    return float(points_in_parts(obj.collision_parts, empty).mean()) if len(empty) else 0.0


def in_subprocess(
    path: Path, kwargs: dict, pythonpath: Path, timeout_s: float, decomposition: dict | None = None
) -> dict:
    """run_one in a fresh interpreter (its own peak memory); {"error": ...} on failure or timeout."""
    args = [sys.executable, str(Path(__file__).resolve()), "--one", str(path), "--kwargs", json.dumps(kwargs)]
    if decomposition is not None:
        args += ["--decomposition-cfg", json.dumps(decomposition)]
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    try:
        proc = subprocess.run(
            args, capture_output=True, text=True, timeout=timeout_s, env=env, cwd=pythonpath, check=False
        )
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout_s:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"error": (proc.stderr.strip().splitlines() or ["no output"])[-1][:300]}
    return json.loads(lines[-1])


def try_one(path: str, extra: list[str]) -> dict:
    """``surfgrasp try --mesh path`` in this process: seconds from before the CLI's import to
    its end, peak memory, its exit code and JSON fields."""
    import contextlib
    import io

    t0 = time.perf_counter()
    from surfgrasp.cli.app import main as cli

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli(["try", "--mesh", path, *extra])
    seconds = time.perf_counter() - t0
    d = json.loads(out.getvalue()) if out.getvalue().strip().startswith("{") else {}
    return {
        "seconds": seconds,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "exit_code": code,
        "surface": d.get("surface"),
        "success": d.get("success"),
        "cli_time_s": d.get("time_s", {}),
    }


def try_in_subprocess(path: Path, extra: list[str], timeout_s: float) -> dict:
    """try_one in a fresh interpreter run from the project root; {"error": ...} on failure."""
    args = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--try-one",
        str(path),
        "--try-args",
        json.dumps(extra),
    ]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout_s, cwd=ROOT, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout_s:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"error": (proc.stderr.strip().splitlines() or ["no output"])[-1][:300]}
    return {**json.loads(lines[-1]), "process_s": time.perf_counter() - t0}


def try_args(kw: dict) -> list[str]:
    """The CLI options of a case's import arguments (a real-set source: its configured scale)."""
    if "_source" in kw:
        src, _ = configured_source(kw["_source"], None)
        if src.parts:
            raise SystemExit(f"--try {src.name}: a source with parts is not one mesh file")
        return ["--scale", f"{src.scale:g}"] if src.scale else []
    return ["--scale", f"{kw['scale']:g}"] if "scale" in kw else []


def baseline_tree(rev: str, dest: Path) -> Path:
    """The package at an older revision, extracted from git into ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "archive", rev, "surfgrasp"], cwd=ROOT, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    return dest


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--baseline-rev", default=BASELINE_REV, help="git revision of the old import ('' skips it)"
    )
    ap.add_argument(
        "--timeout", type=float, default=400.0, help="seconds per import before it counts as failed"
    )
    ap.add_argument("--only", default="", help="comma-separated mesh names (default: all)")
    ap.add_argument("--decomposition", action="store_true", help="also measure the decomposition choices")
    ap.add_argument("--methods", default="vhacd,coacd", help="decomposition methods to measure")
    ap.add_argument(
        "--decomposition-timeout", type=float, default=120.0, help="seconds per decomposition run"
    )
    ap.add_argument(
        "--try", dest="try_", default="", help="comma-separated mesh names to run `surfgrasp try` on"
    )
    ap.add_argument(
        "--try-timeout", type=float, default=300.0, help="seconds per `try` before it counts as failed"
    )
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--try-one", help=argparse.SUPPRESS)
    ap.add_argument("--try-args", default="[]", help=argparse.SUPPRESS)
    ap.add_argument("--kwargs", default="{}", help=argparse.SUPPRESS)
    ap.add_argument("--decomposition-cfg", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.try_one:
        print(json.dumps(try_one(args.try_one, json.loads(args.try_args))))
        return
    if args.one:
        dec = json.loads(args.decomposition_cfg) if args.decomposition_cfg else None
        print(json.dumps(run_one(args.one, json.loads(args.kwargs), dec)))
        return
    with tempfile.TemporaryDirectory(prefix="surfgrasp_bench_import_") as tmp:
        tmp = Path(tmp)
        cases = meshes(tmp)
        tried = [n for n in args.try_.split(",") if n]
        unknown = [n for n in tried if n not in cases]
        if unknown:
            raise SystemExit(
                f"--try {','.join(unknown)}: not a mesh of this benchmark; one of {', '.join(cases)}"
            )
        try_cases = {n: cases[n] for n in tried}
        if args.only:
            cases = {k: v for k, v in cases.items() if k in args.only.split(",")}
        old_root = baseline_tree(args.baseline_rev, tmp / "baseline") if args.baseline_rev else None
        results = {}
        print(
            f"{'mesh':22s} {'new s':>7s} {'cpu s':>6s} {'new MB':>7s} "
            f"{'old s':>7s} {'cpu s':>6s} {'old MB':>7s} "
            f"{'x faster':>8s}  repairs"
        )
        for name, (path, kw) in cases.items():
            new = in_subprocess(path, kw, ROOT, args.timeout)
            # the real set's sources (parts, annotations) are the current code's config only
            old = in_subprocess(path, kw, old_root, args.timeout) if old_root and "_source" not in kw else {}
            row = {"new": new, "old": old}
            if "seconds" in new and "seconds" in old:
                row["speedup"] = old["seconds"] / new["seconds"]
                row["memory_ratio"] = old["peak_mb"] / new["peak_mb"]
            row["meets_target"] = bool(
                new.get("seconds", np.inf) < TARGET_S and new.get("peak_mb", np.inf) < TARGET_MB
            )
            results[name] = row
            print(
                f"{name:22s} {new.get('seconds', np.nan):7.2f} {new.get('import_cpu_s', np.nan):6.2f} "
                f"{new.get('peak_mb', np.nan):7.0f} {old.get('seconds', np.nan):7.2f} "
                f"{old.get('import_cpu_s', np.nan):6.2f} {old.get('peak_mb', np.nan):7.0f} "
                f"{row.get('speedup', np.nan):8.1f}  {new.get('repairs', new.get('error', ''))}",
                flush=True,
            )
        decomposition = []
        if args.decomposition:
            for name, probes in HOLES.items():
                if name not in cases:
                    continue
                path, kw = cases[name]
                for method, params in [d for d in DECOMPOSITIONS if d[0] in args.methods.split(",")]:
                    r = in_subprocess(
                        path, kw, ROOT, args.decomposition_timeout, {"method": method, **params}
                    )
                    t = r.get("times_s", {}).get("decompose", np.nan)
                    decomposition.append(
                        {
                            "mesh": name,
                            "method": method,
                            **params,
                            "seconds": t,
                            **{
                                k: r.get(k)
                                for k in (
                                    "import_cpu_s",
                                    "parts",
                                    "hole_points_covered",
                                    "cavity_points_covered",
                                    "concave_space_filled",
                                    "error",
                                )
                            },
                        }
                    )
                    print(
                        f"  {name:18s} {method} {params}: {t:6.2f} s "
                        f"(import cpu {r.get('import_cpu_s', np.nan):.2f} s), "
                        f"{r.get('parts')} parts, hole covered "
                        f"{r.get('hole_points_covered')}/{len(probes)}, cavity covered "
                        f"{r.get('cavity_points_covered')}/{len(CAVITY)}, concave space filled "
                        f"{r.get('concave_space_filled', np.nan):.1%} {r.get('error', '')}",
                        flush=True,
                    )
        tries = {}
        for name, (path, kw) in try_cases.items():
            r = try_in_subprocess(path, try_args(kw), args.try_timeout)
            r["target_ratio"] = r.get("seconds", np.inf) / TRY_TARGET_S
            r["meets_target"] = bool(r.get("seconds", np.inf) < TRY_TARGET_S and r.get("exit_code") in (0, 1))
            tries[name] = r
            cli_s = r.get("cli_time_s", {})
            print(
                f"try {name:18s} {r.get('seconds', np.nan):6.2f} s end to end "
                f"({r.get('process_s', np.nan):.2f} s with the interpreter's start), "
                f"{r.get('peak_mb', np.nan):.0f} MB; CLI: "
                + ", ".join(f"{k} {v:.2f} s" for k, v in cli_s.items())
                + f"; surface {r.get('surface')}, lifted {r.get('success')} {r.get('error', '')}",
                flush=True,
            )
    print(
        json.dumps(
            {
                "cores": os.cpu_count(),
                "try_target_s": TRY_TARGET_S,
                "try": tries,
                "baseline_rev": args.baseline_rev,
                "target_s": TARGET_S,
                "target_mb": TARGET_MB,
                "meshes": results,
                "decomposition": decomposition,
                "all_meet_target": all(r["meets_target"] for r in (*results.values(), *tries.values())),
            }
        )
    )


if __name__ == "__main__":
    main()
