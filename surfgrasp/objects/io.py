"""Byte-deterministic, atomic object folders.

Layout of ``out_dir``: ``mesh.obj``, ``collision/part_000.obj`` ..., ``meta.json``.
Vertices are written with a fixed 8-decimal format (10 nm), JSON with sorted keys.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import trimesh

from surfgrasp.artifacts import (
    COLLISION_DIR,
    MESH_FILE,
    META_FILE,
    GraspSpec,
    clean_number,
    collision_part_file,
)

from .spec import ObjectModel

FORMAT_VERSION = 1
CANONICAL_FRAME = (
    "O: origin at the footprint centre on the resting plane, lowest point at z=0, "
    "+z up, metres; mugs have the handle toward +x, bags the handle arc in the xz plane. "
    "Grasps: T_obj_grasp maps gripper frame G (+z approach, +y closing, origin between "
    "the pads) into O; 4x4 row-major."
)


def obj_text(mesh: trimesh.Trimesh) -> str:
    """Minimal OBJ text (vertices and 1-based triangles) with fixed float formatting."""
    v = "\n".join(f"v {x:.8f} {y:.8f} {z:.8f}" for x, y, z in np.asarray(mesh.vertices))
    f = "\n".join(f"f {a} {b} {c}" for a, b, c in np.asarray(mesh.faces) + 1)
    return f"{v}\n{f}\n"


def parse_obj(path: Path) -> trimesh.Trimesh:
    """Read an OBJ written by ``obj_text`` (no processing, vertex order kept)."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: missing object file")
    verts, faces = [], []
    try:
        for line in path.read_text().splitlines():
            tok = line.split()
            if tok and tok[0] == "v":
                verts.append([float(t) for t in tok[1:4]])
            elif tok and tok[0] == "f":
                faces.append([int(t.split("/")[0]) - 1 for t in tok[1:4]])
        mesh = trimesh.Trimesh(
            np.array(verts, dtype=np.float64).reshape(-1, 3),
            np.array(faces, dtype=np.int64).reshape(-1, 3),
            process=False,
        )
    except (ValueError, IndexError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: corrupt OBJ ({exc})") from exc
    if len(mesh.faces) == 0 or (len(faces) and np.max(faces) >= len(verts)):
        raise ValueError(f"{path}: corrupt OBJ (no faces or face index out of range)")
    return mesh


def meta_dict(obj: ObjectModel) -> dict:
    """The meta.json content of an object."""
    meta = {
        "format_version": FORMAT_VERSION,
        "name": obj.name,
        "family": obj.family,
        "seed": int(obj.seed),
        "canonical_frame": CANONICAL_FRAME,
        "size": {k: clean_number(v) for k, v in obj.size.items()},
        "grasps": {k: g.to_json() for k, g in obj.grasps.items()},
        "repairs": list(obj.repairs),
        "num_collision_parts": len(obj.collision_parts),
    }
    if obj.import_report:  # external meshes only; seconds vary run to run, so they stay out
        meta["import"] = {k: v for k, v in obj.import_report.items() if k != "times_s"}
    return meta


def _write_tree(obj: ObjectModel, root: Path) -> None:
    (root / COLLISION_DIR).mkdir(parents=True)
    (root / MESH_FILE).write_text(obj_text(obj.mesh))
    for i, part in enumerate(obj.collision_parts):
        collision_part_file(root, i).write_text(obj_text(part))
    (root / META_FILE).write_text(json.dumps(meta_dict(obj), indent=2, sort_keys=True) + "\n")


def write_object(obj: ObjectModel, out_dir: Path) -> None:
    """Write an object folder atomically: build a temp sibling, then rename it into place.

    An existing ``out_dir`` is replaced; on any failure nothing partial is left behind.
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    old = None
    try:
        _write_tree(obj, tmp / "obj")
        if out_dir.exists():
            old = tmp / "old"
            os.replace(out_dir, old)
        os.replace(tmp / "obj", out_dir)
    except BaseException:
        if old is not None and not out_dir.exists():
            os.replace(old, out_dir)
        raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def read_object(directory: Path) -> ObjectModel:
    """Inverse of ``write_object``; FileNotFoundError / ValueError name the bad file."""
    directory = Path(directory)
    meta_path = directory / META_FILE
    if not meta_path.is_file():
        raise FileNotFoundError(f"{meta_path}: missing meta.json")
    try:
        meta = json.loads(meta_path.read_text())
        grasps = {k: GraspSpec.from_json(v) for k, v in meta["grasps"].items()}
        n_parts = int(meta["num_collision_parts"])
        header = (meta["name"], meta["family"], int(meta["seed"]))
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{meta_path}: corrupt meta.json ({exc!r})") from exc
    mesh = parse_obj(directory / MESH_FILE)
    parts = [parse_obj(collision_part_file(directory, i)) for i in range(n_parts)]
    return ObjectModel(
        name=header[0],
        family=header[1],
        seed=header[2],
        mesh=mesh,
        collision_parts=parts,
        grasps=grasps,
        size={k: float(v) for k, v in meta["size"].items()},
        repairs=list(meta["repairs"]),
        import_report=dict(meta.get("import", {})),
    )
