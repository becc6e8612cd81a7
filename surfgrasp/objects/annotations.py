"""Expert grasps annotated by hand on external meshes: one small YAML file per object.

The file maps a surface (``handle``, ``rim``, ``cylinder``) to a grasp in the object's
canonical frame O, the frame the import puts the mesh in (base at z = 0, footprint centred
on the origin, after the source's scale and yaw). A grasp is given either as a frame::

    handle:
      origin_m: [0.05, 0.0, 0.045]   # midway between the pads
      approach: [-1, 0, 0]           # gripper +z, towards the object
      closing: [0, 1, 0]             # gripper +y, the pads' axis
      opening_m: 0.03

or as ``T_obj_grasp`` (a 4 x 4 rigid transform, row-major) with ``opening_m``. Every
grasp must close across material of the imported mesh (both pads outside it, material
between them), so a mistyped number fails at import, naming the file and the surface.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
import yaml

from surfgrasp.artifacts import GraspSpec

from .grasps import closes_across_material, grasp_frame

SURFACES = ("handle", "rim", "cylinder")
FRAME_KEYS = {"origin_m", "approach", "closing", "opening_m"}
MATRIX_KEYS = {"T_obj_grasp", "opening_m"}
# optional, a rim grasp's: the vertical axes its rims turn about (GraspSpec.rim_axes_xy;
# default the footprint centre's); the part check of the lift test reads it (eval/parts.py)
RIM_AXES_KEY = "rim_axes_xy_m"
ORTHONORMAL_TOL = 1e-6
# material the closing segment must cross: scanned cups and bowls have 1 mm walls
MIN_MATERIAL_M = 0.0005


def _vector(value, what: str) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64) if isinstance(value, list) else None
    if v is None or v.shape != (3,) or not np.isfinite(v).all():
        raise ValueError(f"{what} must be a list of 3 finite numbers, got {value!r}")
    return v


def parse_grasp(entry, what: str, max_opening_m: float) -> GraspSpec:
    """One annotated grasp; ValueError naming ``what`` (file and surface) when malformed."""
    if not isinstance(entry, dict):
        # a malformed file, like every other bad input: ValueError (the stages' exit code for it)
        raise ValueError(  # noqa: TRY004
            f"{what}: expected a mapping with {sorted(FRAME_KEYS)} or {sorted(MATRIX_KEYS)}"
        )
    keys = set(entry) - {RIM_AXES_KEY}
    if keys == FRAME_KEYS:
        origin = _vector(entry["origin_m"], f"{what}.origin_m")
        approach = _vector(entry["approach"], f"{what}.approach")
        closing = _vector(entry["closing"], f"{what}.closing")
        if np.linalg.norm(approach) == 0 or np.linalg.norm(closing) == 0:
            raise ValueError(f"{what}: approach and closing must be non-zero")
        cos = abs(approach @ closing) / (np.linalg.norm(approach) * np.linalg.norm(closing))
        if cos > 1e-3:
            raise ValueError(f"{what}: approach and closing must be perpendicular (|cos| = {cos:.3g})")
        T = grasp_frame(origin, approach, closing)
    elif keys == MATRIX_KEYS:
        T = (
            np.asarray(entry["T_obj_grasp"], dtype=np.float64)
            if isinstance(entry["T_obj_grasp"], list)
            else None
        )
        if T is None or T.shape != (4, 4) or not np.isfinite(T).all():
            raise ValueError(f"{what}.T_obj_grasp must be a 4 x 4 list of finite numbers")
        R = T[:3, :3]
        if (
            not np.allclose(T[3], [0, 0, 0, 1])
            or np.abs(R.T @ R - np.eye(3)).max() > ORTHONORMAL_TOL
            or np.linalg.det(R) < 0
        ):
            raise ValueError(f"{what}.T_obj_grasp must be a rigid transform (a rotation and a translation)")
    else:
        raise ValueError(
            f"{what}: keys {sorted(keys)}; expected {sorted(FRAME_KEYS)} or {sorted(MATRIX_KEYS)}"
        )
    opening = entry["opening_m"]
    if isinstance(opening, bool) or not isinstance(opening, (int, float)) or not 0 < opening <= max_opening_m:
        raise ValueError(f"{what}.opening_m must be in (0, {max_opening_m}] m (the Panda's), got {opening!r}")
    axes = entry.get(RIM_AXES_KEY)
    if axes is not None:
        try:
            return GraspSpec(T, float(opening), axes)
        except (ValueError, TypeError):
            raise ValueError(
                f"{what}.{RIM_AXES_KEY} must be a list of [x, y] pairs in metres, got {axes!r}"
            ) from None
    return GraspSpec(T, float(opening))


def read_annotations(path: Path, max_opening_m: float) -> dict[str, GraspSpec]:
    """The grasps of one annotation file, by surface."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: grasp annotation file not found") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(data, dict) or not data:
        raise ValueError(f"{path}: expected a mapping of surface -> grasp, one of {SURFACES}")
    unknown = sorted(set(data) - set(SURFACES))
    if unknown:
        raise ValueError(f"{path}: unknown surface(s) {unknown}; allowed: {list(SURFACES)}")
    return {s: parse_grasp(g, f"{path}: {s}", max_opening_m) for s, g in data.items()}


def check_annotations(mesh: trimesh.Trimesh, grasps: dict[str, GraspSpec], path: Path) -> None:
    """ValueError unless every grasp closes across material of ``mesh`` (the imported one)."""
    for surface, grasp in grasps.items():
        if not closes_across_material(mesh, grasp, MIN_MATERIAL_M):
            raise ValueError(
                f"{path}: {surface} grasp does not close across material of the imported mesh "
                "(a pad starts inside it, or nothing lies between the pads)"
            )
