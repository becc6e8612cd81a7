"""Hostile input at the command line: every refusal is one line naming the input, with exit
status 2 (bad input) or 3 (internal error), and leaves every file as it was.

Each case builds its inputs in a fresh folder (tiny synthetic meshes, clouds, grasps and an
untrained model), snapshots the folder, runs `surfgrasp ...` in it and compares.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from surfgrasp import io
from surfgrasp.cli.app import main
from surfgrasp.models.config import ModelConfig
from surfgrasp.models.io import save_model
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.synthetic import surface_points

ROOT = Path(__file__).resolve().parents[1]
MPU = 0.07
GOOD_T = np.eye(4)
GOOD_T[:3, 3] = [0.05, 0.0, 0.04]


# -- inputs -------------------------------------------------------------------------------
def models(t: Path, variant: str = "ok") -> Path:
    """A tiny untrained handle model with its demonstration, optionally broken."""
    d = t / "models" / "handle"
    net = LocalSurfaceModel(ModelConfig(code_dim=8, hidden=32), torch.Generator().manual_seed(0))
    if variant == "nan_weights":
        with torch.no_grad():
            next(net.parameters()).fill_(float("nan"))
    save_model(d, net)
    demo = {
        "surface": "handle",
        "anchor": "none",
        "T_obj_demo": GOOD_T.tolist(),
        "T_A_G": np.eye(4).tolist(),
        "opening_m": 0.02,
        "metres_per_unit": MPU,
        "sphere_radius_units": 0.5,
        "pre_aligned": False,
    }
    if variant == "truncated":
        data = (d / "model.safetensors").read_bytes()
        (d / "model.safetensors").write_bytes(data[: len(data) // 2])
    elif variant == "wrong_shapes":
        cfg = json.loads((d / "config.json").read_text())
        cfg["hidden"] = 64
        (d / "config.json").write_text(json.dumps(cfg))
    elif variant == "config_not_json":
        (d / "config.json").write_text("{hidden: 32")
    elif variant == "config_unknown_field":
        cfg = json.loads((d / "config.json").read_text())
        cfg["hiden"] = 32
        (d / "config.json").write_text(json.dumps(cfg))
    elif variant == "demo_missing_field":
        del demo["T_A_G"]
    elif variant == "demo_nan_opening":
        demo["opening_m"] = float("nan")
    io.write_json(d / "demo.json", demo)
    return t / "models"


def cloud(t: Path, pts, name: str = "cloud.npy") -> Path:
    path = t / name
    np.save(path, np.asarray(pts))
    return path


def truncated_cloud(t: Path, name: str, ascii_: bool) -> Path:
    """A PLY or PCD file of good_points() with its last 300 bytes cut off: Open3D reads it
    padded with (0, 0, 0) points."""
    import open3d as o3d

    path = t / name
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(good_points()))
    o3d.io.write_point_cloud(str(path), pcd, write_ascii=ascii_)
    path.write_bytes(path.read_bytes()[:-300])
    return path


def good_points(n: int = 500) -> np.ndarray:
    return surface_points(n, np.random.default_rng(0), extent=0.9) * MPU + GOOD_T[:3, 3]


def text(t: Path, name: str, content: str | bytes) -> Path:
    path = t / name
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)  # type: ignore[operator]
    return path


def mesh(t: Path, name: str = "box.obj", size: float = 0.08, mesh_: trimesh.Trimesh | None = None) -> Path:
    """A closed mesh file: a box with sides ``size`` (file units) unless ``mesh_`` is given."""
    path = t / name
    (mesh_ if mesh_ is not None else trimesh.creation.box([size, size * 0.8, size * 1.2])).export(path)
    return path


def grasp(t: Path, T=GOOD_T, opening=0.03, raw: str | None = None) -> Path:
    path = t / "grasp.json"
    path.write_text(
        raw
        if raw is not None
        else json.dumps({"T_world_grasp": np.asarray(T).tolist(), "opening_m": opening})
    )
    return path


def rot_z(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    T = GOOD_T.copy()
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def with_T(change: Callable[[np.ndarray], None]) -> np.ndarray:
    T = GOOD_T.copy()
    change(T)
    return T


def transfer(t: Path, *extra, cloud_path: Path | None = None, variant: str = "ok") -> list[str]:
    src = cloud_path if cloud_path is not None else cloud(t, good_points())
    return [
        "transfer",
        "--cloud",
        str(src),
        "--surface",
        "handle",
        "--models",
        str(models(t, variant)),
        "--steps",
        "3",
        *map(str, extra),
    ]


def lift(t: Path, grasp_path: Path, *extra) -> list[str]:
    return ["lift", "--mesh", str(mesh(t)), "--grasp", str(grasp_path), *map(str, extra)]


def try_(t: Path, *extra, mesh_path: Path | None = None) -> list[str]:
    return [
        "try",
        "--mesh",
        str(mesh_path or mesh(t)),
        "--models",
        str(models(t)),
        "--steps",
        "3",
        *map(str, extra),
    ]


# -- cases --------------------------------------------------------------------------------
@dataclass
class Case:
    argv: Callable[[Path], list[str]]
    code: int
    message: str  # a regular expression the one line must contain
    params: dict | None = None  # dotted overrides of the project's params.yaml
    params_text: str | None = None  # or the params.yaml text itself


A, G, M, C, P, F = "args", "grasp", "mesh", "cloud", "params", "model"
CASES: dict[str, Case] = {
    # arguments
    f"{A}-yaw-nan": Case(lambda t: try_(t, "--yaw", "nan"), 2, r"--yaw: 'nan' is not allowed.*finite"),
    f"{A}-yaw-inf": Case(lambda t: try_(t, "--yaw", "inf"), 2, r"--yaw: 'inf' is not allowed"),
    f"{A}-yaw-text": Case(lambda t: try_(t, "--yaw", "north"), 2, r"--yaw: 'north' is not a number"),
    f"{A}-steps-negative": Case(
        lambda t: transfer(t, "--steps", "-5"), 2, r"--steps: -5 is not allowed.*>= 1"
    ),
    f"{A}-steps-zero-try": Case(lambda t: try_(t, "--steps", "0"), 2, r"--steps: 0 is not allowed"),
    f"{A}-max-points-zero": Case(
        lambda t: transfer(t, "--max-points", "0"), 2, r"--max-points: 0 is not allowed.*>= 1"
    ),
    f"{A}-scale-zero": Case(lambda t: try_(t, "--scale", "0"), 2, r"--scale: '0' is not allowed.*> 0"),
    f"{A}-scale-negative": Case(lambda t: lift(t, grasp(t), "--scale", "-1"), 2, r"--scale: '-1'.*mirror"),
    f"{A}-scale-nan": Case(lambda t: try_(t, "--scale", "nan"), 2, r"--scale: 'nan' is not allowed"),
    f"{A}-scale-with-cloud": Case(
        lambda t: transfer(t, "--scale", "0.001"), 2, r"--scale applies to --mesh only"
    ),
    f"{A}-seed-negative": Case(
        lambda t: try_(t, "--seed", "-1"), 2, r"--seed: -1 is not allowed.*\[0, 4294967295\]"
    ),
    f"{A}-seed-huge": Case(lambda t: transfer(t, "--seed", str(2**64)), 2, r"--seed: \d+ is not allowed"),
    f"{A}-device-unknown": Case(lambda t: transfer(t, "--device", "gpu0"), 2, r"--device: 'gpu0' is not"),
    f"{A}-device-missing-cuda": Case(
        lambda t: transfer(t, "--device", "cuda:7"), 2, r"--device: 'cuda:7': this machine has"
    ),
    f"{A}-surface-unknown": Case(lambda t: try_(t, "--surface", "spout"), 2, r"unknown surface 'spout'"),
    f"{A}-row-unknown": Case(
        lambda t: transfer(t, "--row", "teapots-spout"),
        2,
        r"unknown row 'teapots-spout': choose one of .*mugs-handle",
    ),
    f"{A}-mesh-missing-option": Case(lambda t: ["try", "--yaw", "3"], 2, r"required: --mesh"),
    f"{A}-out-is-a-folder": Case(lambda t: transfer(t, "--out", str(t)), 2, r"--out .*: is a directory"),
    f"{A}-out-overwrites-input": Case(
        lambda t: transfer(t, "--out", str(t / "cloud.npy")), 2, r"--out .*cloud.npy: is also an input"
    ),
    f"{A}-trace-under-a-file": Case(
        lambda t: try_(t, "--trace", str(text(t, "f.txt", "x") / "t.rrd")),
        2,
        r"--trace .*f.txt is a file, not a folder",
    ),
    # grasp JSON of `lift`
    f"{G}-missing": Case(lambda t: lift(t, t / "nope.json"), 2, r"nope.json: no such grasp file"),
    f"{G}-not-json": Case(lambda t: lift(t, grasp(t, raw="{not json")), 2, r"grasp.json: not valid JSON"),
    f"{G}-a-list": Case(lambda t: lift(t, grasp(t, raw="[1, 2]")), 2, r"grasp.json: not a grasp JSON"),
    f"{G}-missing-opening": Case(
        lambda t: lift(t, grasp(t, raw=json.dumps({"T_world_grasp": GOOD_T.tolist()}))),
        2,
        r"not a grasp JSON .*opening_m",
    ),
    f"{G}-3x3": Case(lambda t: lift(t, grasp(t, np.eye(3))), 2, r"must be a 4x4 matrix, got shape \(3, 3\)"),
    f"{G}-nan-pose": Case(
        lambda t: lift(t, grasp(t, with_T(lambda T: T.__setitem__((0, 3), np.nan)))),
        2,
        r"T_world_grasp has 1 NaN or infinite entries",
    ),
    f"{G}-bottom-row": Case(
        lambda t: lift(t, grasp(t, with_T(lambda T: T.__setitem__((3, 2), 1.0)))),
        2,
        r"bottom row is \[0.0, 0.0, 1.0, 1.0\]; a rigid pose has \[0, 0, 0, 1\]",
    ),
    f"{G}-not-orthonormal": Case(
        lambda t: lift(t, grasp(t, with_T(lambda T: T.__setitem__((0, 1), 0.3)))),
        2,
        r"rotation is not orthonormal .*tolerance 0.0001",
    ),
    f"{G}-scaled-rotation": Case(
        lambda t: lift(t, grasp(t, rot_z(30) * [[2], [2], [2], [1]])), 2, r"not orthonormal"
    ),
    f"{G}-reflection": Case(
        lambda t: lift(t, grasp(t, with_T(lambda T: T.__setitem__((2, 2), -1.0)))),
        2,
        r"determinant -1 \(a reflection\)",
    ),
    f"{G}-opening-nan": Case(
        lambda t: lift(t, grasp(t, opening=float("nan"))), 2, r"opening_m = nan m is not allowed.*\(0, 0.08\]"
    ),
    f"{G}-opening-negative": Case(lambda t: lift(t, grasp(t, opening=-0.05)), 2, r"opening_m = -0.05 m"),
    f"{G}-opening-10m": Case(
        lambda t: lift(t, grasp(t, opening=10.0)), 2, r"opening_m = 10 m is not allowed"
    ),
    f"{G}-opening-text": Case(lambda t: lift(t, grasp(t, opening="wide")), 2, r"opening_m must be a number"),
    # meshes
    f"{M}-missing": Case(lambda t: try_(t, mesh_path=t / "cup.obj"), 2, r"cup.obj: no such mesh file"),
    f"{M}-unsupported": Case(
        lambda t: try_(t, mesh_path=text(t, "cup.xyz", "1 2 3")),
        2,
        r"cup.xyz: unsupported mesh format '.xyz' \(use .obj",
    ),
    f"{M}-empty-file": Case(
        lambda t: try_(t, mesh_path=text(t, "cup.obj", "")), 2, r"cup.obj: the mesh file is empty"
    ),
    f"{M}-junk": Case(
        lambda t: ["lift", "--mesh", str(text(t, "j.stl", b"\x00junk" * 9)), "--grasp", str(grasp(t))],
        2,
        r"j.stl: (unreadable or corrupt|mesh has no faces)",
    ),
    f"{M}-folder-not-shapenet": Case(lambda t: try_(t, mesh_path=t), 2, r"not a mesh file \(a folder needs"),
    f"{M}-nan-vertex": Case(
        lambda t: try_(
            t,
            mesh_path=text(
                t,
                "nan.obj",
                "v nan 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 3 4\nf 1 2 4\nf 2 3 4\n",
            ),
        ),
        2,
        r"nan.obj: 1 mesh vertices are NaN or infinite",
    ),
    f"{M}-millimetres": Case(
        lambda t: try_(t, mesh_path=mesh(t, "mug_mm.obj", size=80.0)),
        2,
        r"mug_mm.obj: the mesh is 96 m tall .*did you mean --scale 0.001 \(millimetres\)\?",
    ),
    f"{M}-millimetres-transfer": Case(
        lambda t: ["transfer", "--mesh", str(mesh(t, "mm.obj", size=80.0)), "--models", str(models(t))],
        2,
        r"did you mean --scale 0.001",
    ),
    f"{M}-scale-twice": Case(
        lambda t: lift(t, grasp(t), "--scale", "0.001"),
        2,
        r"box.obj: the mesh is 9.6e-05 m tall .* with --scale 0.001.*did you mean --scale 1 ",
    ),
    f"{M}-too-many-faces": Case(
        lambda t: try_(t, mesh_path=mesh(t, "ball.obj", mesh_=trimesh.creation.icosphere(3, radius=0.05))),
        2,
        r"ball.obj: 1,280 faces exceed the limit of 500 \(inputs.max_mesh_faces\)",
        params={"inputs.max_mesh_faces": 500},
    ),
    # clouds
    f"{C}-empty": Case(
        lambda t: transfer(t, cloud_path=cloud(t, np.zeros((0, 3)))), 2, r"the point cloud is empty"
    ),
    f"{C}-nan": Case(
        lambda t: transfer(t, cloud_path=cloud(t, np.vstack([good_points(), [[np.nan] * 3]]))),
        2,
        r"1 points are NaN or infinite",
    ),
    f"{C}-inf": Case(
        lambda t: transfer(t, cloud_path=cloud(t, np.vstack([good_points(), [[0, np.inf, 0]]]))),
        2,
        r"NaN or infinite",
    ),
    f"{C}-two-columns": Case(
        lambda t: transfer(t, cloud_path=cloud(t, np.zeros((50, 2)))),
        2,
        r"expected an \(N, 3\) array of points, got shape \(50, 2\)",
    ),
    f"{C}-strings": Case(
        lambda t: transfer(t, cloud_path=cloud(t, np.array([["a", "b", "c"]] * 20))),
        2,
        r"expected real-valued coordinates, got dtype <U1",
    ),
    f"{C}-too-few": Case(lambda t: transfer(t, cloud_path=cloud(t, good_points(5))), 2, r"only 5 points"),
    f"{C}-oversized": Case(
        lambda t: transfer(t, "--max-points", "200"), 2, r"500 points exceed the limit of 200"
    ),
    f"{C}-oversized-config": Case(
        lambda t: transfer(t), 2, r"500 points exceed the limit of 100", params={"transfer.max_points": 100}
    ),
    f"{C}-ply-header-announces-1e9": Case(
        lambda t: transfer(
            t,
            cloud_path=text(
                t,
                "big.ply",
                "ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n0 0 0\n",
            ),
        ),
        2,
        r"big.ply: 1,000,000,000 points exceed the limit of 200,000",
    ),
    f"{C}-millimetres": Case(
        lambda t: transfer(t, cloud_path=cloud(t, good_points() * 1000)),
        2,
        r"the cloud is .* m tall .*is it in millimetres\? the CLI reads metres",
    ),
    f"{C}-pickled-npy": Case(
        lambda t: transfer(t, cloud_path=cloud(t, np.array([{"x": 1}], dtype=object))),
        2,
        r"not a readable .npy array",
    ),
    f"{C}-truncated-binary-ply": Case(
        lambda t: transfer(t, cloud_path=truncated_cloud(t, "cut.ply", ascii_=False)),
        2,
        r"cut.ply: truncated PLY file: its header declares 500 vertices, the file holds 4\d\d$",
    ),
    f"{C}-truncated-ascii-pcd": Case(
        lambda t: transfer(t, cloud_path=truncated_cloud(t, "cut.pcd", ascii_=True)),
        2,
        r"cut.pcd: truncated PCD file: its header declares 500 points, the file holds 4\d\d$",
    ),
    f"{C}-junk-ply": Case(
        lambda t: transfer(t, cloud_path=text(t, "c.ply", "not a ply")), 2, r"c.ply: not a readable PLY"
    ),
    # model folders
    f"{F}-missing-folder": Case(
        lambda t: transfer(t)[:5] + ["--models", str(t / "none"), "--steps", "3"],
        2,
        r"none: model directory not found",
    ),
    f"{F}-truncated-weights": Case(
        lambda t: transfer(t, variant="truncated"),
        2,
        r"model.safetensors: unreadable or truncated safetensors file",
    ),
    f"{F}-wrong-shapes": Case(
        lambda t: transfer(t, variant="wrong_shapes"),
        2,
        r"model.safetensors does not match .*config.json .*size mismatch",
    ),
    f"{F}-config-not-json": Case(
        lambda t: transfer(t, variant="config_not_json"), 2, r"config.json: not a usable model config"
    ),
    f"{F}-config-unknown-field": Case(
        lambda t: transfer(t, variant="config_unknown_field"),
        2,
        r"config.json: not a usable model config .*hiden",
    ),
    f"{F}-nan-weights": Case(
        lambda t: transfer(t, variant="nan_weights"), 2, r"holds NaN or infinite weights"
    ),
    f"{F}-demo-missing-field": Case(
        lambda t: transfer(t, variant="demo_missing_field"), 2, r"demo.json: missing field\(s\) T_A_G"
    ),
    f"{F}-demo-nan-opening": Case(
        lambda t: transfer(t, variant="demo_nan_opening"),
        2,
        r"demo.json: 'opening_m' must be a finite number > 0",
    ),
    # compare
    "compare-unknown-store-scheme": Case(
        lambda t: ["compare", "--tracking-uri", "foo://bar"],
        2,
        r"--tracking-uri foo://bar: unsupported scheme 'foo'",
    ),
    "compare-uri-with-a-password": Case(
        lambda t: ["compare", "--tracking-uri", "http://ann:s3cret@127.0.0.1:9/"],
        2,
        r"^surfgrasp compare: error: --tracking-uri: the tracking URI holds a password; put the "
        r"credentials in MLFLOW_TRACKING_USERNAME/MLFLOW_TRACKING_PASSWORD[^@]*$",
    ),
    "compare-server-not-answering": Case(
        lambda t: ["compare", "--tracking-uri", "http://127.0.0.1:9/"],
        2,
        r"--tracking-uri http://127.0.0.1:9/: the MLflow server did not answer \(5 s a request",
    ),
    "compare-markdown-is-a-folder": Case(
        lambda t: ["compare", "--tracking-uri", "sqlite:///x.db", "--markdown", str(t)],
        2,
        r"--markdown .*: is a directory",
    ),
    # params.yaml of the project
    f"{P}-not-yaml": Case(
        lambda t: transfer(t),
        2,
        r"params.yaml: not valid YAML at line \d+, column \d+ \(expected",
        params_text="transfer:\n  max_points: [1, 2\n",
    ),
    f"{P}-wrong-type": Case(
        lambda t: transfer(t),
        2,
        r"params.yaml: bad value for 'transfer.max_points'",
        params={"transfer.max_points": "lots"},
    ),
    f"{P}-unknown-key": Case(
        lambda t: transfer(t),
        2,
        r"unknown config key 'transfer.max_pointz'",
        params={"transfer.max_pointz": 3},
    ),
    f"{P}-negative-limit": Case(
        lambda t: transfer(t),
        2,
        r"params.yaml: .*inputs.min_object_size_m = -1.0: must be > 0",
        params={"inputs.min_object_size_m": -1.0},
    ),
    f"{P}-empty-size-range": Case(
        lambda t: transfer(t),
        2,
        r"params.yaml: inputs.min_object_size_m = 0.5: must be below max_object_size_m = 0.1",
        params={"inputs.min_object_size_m": 0.5, "inputs.max_object_size_m": 0.1},
    ),
    f"{P}-zero-max-points": Case(
        lambda t: transfer(t),
        2,
        r"transfer.max_points = 0: must be >= 1",
        params={"transfer.max_points": 0},
    ),
    f"{P}-a-list": Case(
        lambda t: transfer(t),
        2,
        r"params.yaml: not a surfgrasp config \(a list, not a mapping of config groups\)",
        params_text="- 1\n- 2\n",
    ),
}


def make_project(base: Path, case: Case) -> Path:
    """A project (found through DVC_ROOT) whose params.yaml carries the case's changes."""
    from omegaconf import OmegaConf

    proj = base / "project"
    proj.mkdir()
    for marker in ("dvc.yaml", "pyproject.toml"):
        (proj / marker).write_text((ROOT / marker).read_text())
    if case.params_text is not None:
        (proj / "params.yaml").write_text(case.params_text)
        return proj
    cfg = OmegaConf.load(ROOT / "params.yaml")
    OmegaConf.set_struct(cfg, False)
    for key, value in (case.params or {}).items():
        OmegaConf.update(cfg, key, value, force_add=True)
    (proj / "params.yaml").write_text(OmegaConf.to_yaml(cfg))
    return proj


def snapshot(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
        for p in sorted(folder.rglob("*"))
    }


def run_case(case: Case, tmp_path: Path, monkeypatch, capfd) -> tuple[int, str]:
    work, temp = tmp_path / "work", tmp_path / "systemp"
    work.mkdir()
    temp.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(tempfile, "tempdir", str(temp))  # V-HACD's scratch folders land in the snapshot
    if case.params is not None or case.params_text is not None:
        monkeypatch.setenv("DVC_ROOT", str(make_project(tmp_path, case)))
    else:
        monkeypatch.delenv("DVC_ROOT", raising=False)
    argv = case.argv(work)
    before = snapshot(tmp_path)
    capfd.readouterr()
    code = main(argv)
    _, err = capfd.readouterr()
    assert snapshot(tmp_path) == before, "a refused command created or changed a file"
    return code, err


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_exit_2_and_touches_nothing(name, tmp_path, monkeypatch, capfd):
    case = CASES[name]
    code, err = run_case(case, tmp_path, monkeypatch, capfd)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert re.search(r"^surfgrasp( \w+)?: error: ", lines[0]), lines[0]
    assert re.search(case.message, lines[0]), lines[0]
    assert code == case.code


def _unreadable(t: Path) -> list[str]:
    argv = transfer(t)
    (t / "cloud.npy").chmod(0)
    return argv


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_unreadable_cloud(tmp_path, monkeypatch, capfd):
    code, err = run_case(Case(_unreadable, 2, ""), tmp_path, monkeypatch, capfd)
    assert code == 2 and "cloud.npy: file is not readable (permission denied)" in err


# -- internal errors ----------------------------------------------------------------------
def _boom(*args, **kwargs):
    raise RuntimeError("fitting exploded\non two lines")


@pytest.mark.parametrize("verbose", [False, True])
def test_unexpected_exception_is_exit_3_one_line_traceback_only_with_v(verbose, tmp_path, monkeypatch, capfd):
    monkeypatch.setattr("surfgrasp.transfer.auto.transfer_best", _boom)
    case = Case(lambda t: (["-v"] if verbose else []) + transfer(t, "--out", str(t / "g.json")), 3, "")
    code, err = run_case(case, tmp_path, monkeypatch, capfd)
    assert code == 3
    last = err.strip().splitlines()[-1]
    assert last == (
        "surfgrasp transfer: internal error: RuntimeError: fitting exploded on two lines"
        + ("" if verbose else " (run with -v for the traceback)")
    )
    assert ("Traceback" in err) is verbose
    if not verbose:
        assert len([ln for ln in err.splitlines() if ln.strip() and not ln.startswith("INFO")]) == 1


def test_verbose_after_the_subcommand_is_accepted(tmp_path, monkeypatch, capfd):
    monkeypatch.setattr("surfgrasp.transfer.auto.transfer_best", _boom)
    code, err = run_case(Case(lambda t: transfer(t, "-v"), 3, ""), tmp_path, monkeypatch, capfd)
    assert code == 3 and "Traceback" in err


# -- the real process: `python -m surfgrasp.cli` ---------------------------------------------
def test_python_dash_m_registers_every_subcommand_and_exits_with_the_code(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("DVC_ROOT", None)
    ok = subprocess.run(
        [sys.executable, "-m", "surfgrasp.cli", "try", "--help"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        check=False,
    )
    assert ok.returncode == 0 and "--yaw" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "surfgrasp.cli", "try", "--mesh", "m.obj", "--yaw", "nan"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        check=False,
    )
    assert bad.returncode == 2 and "invalid choice" not in bad.stderr
    assert bad.stderr.strip().splitlines() == [
        (
            "surfgrasp try: error: argument --yaw: 'nan' is not allowed: the yaw in degrees must be a finite "
            "number (see `surfgrasp try --help`)"
        )
    ]
    assert list(tmp_path.iterdir()) == []


# -- a scan that sees nothing (PyBullet) -----------------------------------------------------
@pytest.mark.sim
def test_try_with_an_empty_scan_is_a_clear_error(tmp_path, monkeypatch, capfd):
    """Cameras whose far plane stops before the object see nothing: a clear error naming the
    mesh and the yaw, not a traceback from fitting."""
    case = Case(
        lambda t: try_(t, "--yaw", "30"),
        2,
        r"box.obj: the scan at yaw 30 deg holds 0 points .*outside the cameras' view",
        params={"sim.scan.far_m": 0.1},
    )
    code, err = run_case(case, tmp_path, monkeypatch, capfd)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err
    assert re.search(case.message, lines[0]), lines[0]


# -- the limits and the package ------------------------------------------------------------
def test_input_limit_defaults_match_conf():
    """Outside a project the CLI uses InputLimits' defaults: they must be conf/'s values."""
    from dataclasses import asdict

    from omegaconf import OmegaConf

    from surfgrasp.config.inputs import InputLimits

    assert asdict(InputLimits()) == OmegaConf.to_container(OmegaConf.load(ROOT / "conf/inputs/default.yaml"))


def test_the_library_never_imports_the_cli():
    """surfgrasp/cli/ sits on top: no module outside it imports it (sweep/compare.py used to,
    inside a function, to dodge a cycle)."""
    import ast

    offenders = []
    for path in sorted((ROOT / "surfgrasp").rglob("*.py")):
        if "cli" in path.relative_to(ROOT / "surfgrasp").parts[:1]:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [
                f"{path.name}: {n}" for n in names if n == "surfgrasp.cli" or n.startswith("surfgrasp.cli.")
            ]
    assert offenders == []


def test_no_external_object_name_can_place_a_file_outside_data_meshes(tmp_path):
    """A folder source names its objects by their files' stems: a stem that is not a plain
    name is refused before anything is imported or written (the named sources are checked
    at compose time)."""
    from surfgrasp.config.schema import ExternalSource
    from surfgrasp.pipeline.prepare import external_name

    source = ExternalSource(path="meshes/", family="mug")
    assert external_name(source, tmp_path / "cup.obj", many=True) == "external_cup"
    with pytest.raises(ValueError, match=r"the object name = 'external_\.\.': must be a name"):
        external_name(source, tmp_path / "...obj", many=True)
    named = ExternalSource(path="meshes/", family="mug", name="real")
    with pytest.raises(ValueError, match=r"the object name = 'real_a b': must be a name"):
        external_name(named, tmp_path / "a b.obj", many=True)


def test_compare_never_prints_a_password_and_bounds_its_http_wait(tmp_path, monkeypatch, capfd):
    from surfgrasp.tracking.mlflow_run import HTTP_DEFAULTS

    for key in HTTP_DEFAULTS:
        monkeypatch.delenv(key, raising=False)
    for sub in "abc":
        (tmp_path / sub).mkdir()
    code, err = run_case(CASES["compare-uri-with-a-password"], tmp_path / "a", monkeypatch, capfd)
    assert code == 2 and "s3cret" not in err and "ann" not in err
    code, err = run_case(CASES["compare-server-not-answering"], tmp_path / "b", monkeypatch, capfd)
    assert code == 2 and "Retrying" not in err  # urllib3's retry warnings stay quiet
    # MLflow's own defaults wait over 4 minutes (7 retries, 120 s a request); ours a few seconds
    assert int(os.environ["MLFLOW_HTTP_REQUEST_MAX_RETRIES"]) <= 1
    assert float(os.environ["MLFLOW_HTTP_REQUEST_TIMEOUT"]) <= 5
    monkeypatch.setenv("MLFLOW_HTTP_REQUEST_TIMEOUT", "2")  # the user's setting wins and is named
    code, err = run_case(CASES["compare-server-not-answering"], tmp_path / "c", monkeypatch, capfd)
    assert code == 2 and "(2 s a request" in err
