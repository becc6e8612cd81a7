"""External meshes (OBJ/STL/PLY/GLB, ShapeNet layout) into the canonical frame O.

Every repair applied is reported in ``ObjectModel.repairs`` and, with the seconds of each
step, in ``ObjectModel.import_report``; a remesh (voxel) is never silent. Errors name the
file and what is wrong with it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

import numpy as np
import trimesh

from .collision import convex_decompose
from .import_config import DecompositionConfig, ImportConfig
from .repair import ImportReport, repair_mesh
from .spec import ObjectModel

SUPPORTED_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
SHAPENET_MESH = Path("models") / "model_normalized.obj"
FOOTPRINT_BAND_M = 1e-3  # vertices this close to the lowest point form the footprint
FOOTPRINT_BAND_FRAC = 0.01  # ... or this fraction of the height, if larger


def resolve_path(path) -> Path:
    """The mesh file for a file path or a ShapeNet ``<synset>/<model_id>`` folder."""
    path = Path(path)
    if path.is_dir() and (path / SHAPENET_MESH).is_file():
        return path / SHAPENET_MESH
    if not path.is_file():
        raise FileNotFoundError(f"{path}: mesh file not found")
    if path.suffix.lower() not in SUPPORTED_SUFFIXES:
        raise ValueError(f"{path}: unsupported mesh format {path.suffix!r}; use one of {SUPPORTED_SUFFIXES}")
    return path


def read_mesh(path: Path) -> trimesh.Trimesh:
    """Raw triangles of a file (scenes flattened), unprocessed."""
    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise ValueError(f"{path}: unreadable or corrupt mesh file ({type(exc).__name__}: {exc})") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(f"{path}: mesh has no faces (empty or corrupt file)")
    return loaded


def footprint_centre_xy(mesh: trimesh.Trimesh) -> np.ndarray:
    """(2,) centre of the bounding box of the vertices on the resting plane (lowest z)."""
    z = mesh.vertices[:, 2]
    band = max(FOOTPRINT_BAND_M, FOOTPRINT_BAND_FRAC * float(np.ptp(z)))
    foot = mesh.vertices[z <= z.min() + band, :2]
    return 0.5 * (foot.min(axis=0) + foot.max(axis=0))


def to_canonical(
    mesh: trimesh.Trimesh,
    scale: float | None,
    target_height_m: float | None,
    y_up: bool,
    yaw_rad: float = 0.0,
) -> trimesh.Trimesh:
    """Rotate y-up to z-up if asked, yaw about +z, scale, then lowest point to z=0 and the
    footprint centre to the origin (a mug's handle does not shift its origin)."""
    if scale is not None and target_height_m is not None:
        raise ValueError("give scale or target_height_m, not both")
    mesh = mesh.copy()
    if y_up:
        mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    if yaw_rad:
        mesh.apply_transform(trimesh.transformations.rotation_matrix(yaw_rad, [0, 0, 1]))
    if target_height_m is not None:
        scale = target_height_m / float(mesh.extents[2])
    if scale is not None:
        mesh.apply_scale(scale)
    cx, cy = footprint_centre_xy(mesh)
    mesh.apply_translation([-cx, -cy, -mesh.bounds[0, 2]])
    return mesh


def load_external(
    path,
    *,
    scale: float | None = None,
    target_height_m: float | None = None,
    y_up: bool = False,
    yaw_rad: float = 0.0,
    name: str | None = None,
    cfg: ImportConfig | None = None,
    parts: Sequence[tuple[Path, np.ndarray]] = (),
) -> ObjectModel:
    """Load a mesh file into an ObjectModel in O (family 'external', seed -1, no grasps).

    ``scale`` multiplies file units into metres; ``target_height_m`` instead scales to a
    height. ``y_up`` rotates a y-up file (ShapeNet) so its up becomes +z; ``yaw_rad`` then
    turns it about +z (e.g. -pi/2 puts pybullet_data's +y mug handle at +x). The mesh is
    repaired per body (surfgrasp/objects/repair.py) and decomposed into convex collision
    parts; ``ObjectModel.import_report`` holds the repairs and the seconds of each step.
    ``parts`` are further files of the same object, each with the (4, 4) transform that
    places it in ``path``'s frame (file units); they are joined before the repair.
    Raises FileNotFoundError / ValueError naming the file.
    """
    cfg = cfg or ImportConfig()
    report = ImportReport()
    t0 = time.perf_counter()
    file = resolve_path(path)
    with report.timed("read"):
        raw = read_mesh(file)
        if parts:
            placed = [read_mesh(resolve_path(p)).apply_transform(T) for p, T in parts]
            raw = trimesh.util.concatenate([raw, *placed])
    mesh = repair_mesh(raw, str(file), cfg.repair, report)
    with report.timed("canonical"):
        mesh = to_canonical(mesh, scale, target_height_m, y_up, yaw_rad)
    with report.timed("decompose"):
        parts = convex_decompose(mesh, cfg.collision)
    report.collision = {
        **{f.name: getattr(cfg.collision, f.name) for f in fields(DecompositionConfig)},
        "parts": len(parts),
    }
    report.times_s["total"] = time.perf_counter() - t0
    lo, hi = mesh.bounds
    size = {
        "extent_x_m": float(hi[0] - lo[0]),
        "extent_y_m": float(hi[1] - lo[1]),
        "extent_z_m": float(hi[2] - lo[2]),
        "height_m": float(hi[2] - lo[2]),
    }
    default = file.parent.parent.name if file.name == SHAPENET_MESH.name else file.stem
    return ObjectModel(
        name=name or default,
        family="external",
        seed=-1,
        mesh=mesh,
        collision_parts=parts,
        grasps={},
        size=size,
        repairs=list(report.repairs),
        import_report=report.to_json(),
    )
