"""Expert grasp frames and the 'closes across material' check.

Gripper frame G (docs/conventions.md): +z approach, +y closing axis, x = y cross z, origin
midway between the fingertip pads, which sit at +-opening/2 along y.
"""

from __future__ import annotations

import numpy as np
import trimesh

from surfgrasp.artifacts import GraspSpec

from .params import GraspParams


def grasp_frame(origin, approach, closing) -> np.ndarray:
    """T_obj_grasp (4, 4) from an origin and the approach / closing directions in O."""
    z = np.asarray(approach, dtype=np.float64)
    y = np.asarray(closing, dtype=np.float64)
    z = z / np.linalg.norm(z)
    y = y - z * (y @ z)  # exact orthogonality even for slightly skewed inputs
    y = y / np.linalg.norm(y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    T[:3, 3] = origin
    return T


def make_grasp(
    origin, approach, closing, material_m: float, clearance_m: float, gp: GraspParams
) -> GraspSpec:
    """Grasp whose opening is the material width plus a clearance on each side."""
    opening = material_m + 2.0 * clearance_m
    if opening > gp.max_opening_m + 1e-12:
        raise ValueError(f"grasp opening {opening:.4f} m exceeds the Panda's {gp.max_opening_m} m")
    return GraspSpec(grasp_frame(origin, approach, closing), opening)


def side_grasp(width_x_m: float, width_y_m: float, height_m: float, gp: GraspParams) -> GraspSpec:
    """Cylinder-surface grasp: approach +x (coming from -x), close along y.

    The origin sits on the axis when the near half width is within finger reach,
    otherwise ``side_reach_m`` past the near face; height is a fraction of body height.
    """
    x = -0.5 * width_x_m + min(0.5 * width_x_m, gp.side_reach_m)
    origin = (x, 0.0, gp.cylinder_height_frac * height_m)
    return make_grasp(origin, (1, 0, 0), (0, 1, 0), width_y_m, gp.cylinder_clearance_m, gp)


def rim_grasp(
    rim_x_m: float,
    rim_z_m: float,
    wall_m: float,
    gp: GraspParams,
    centre_xy=(0.0, 0.0),
    slope: float = 0.0,
    axes_xy=None,
) -> GraspSpec:
    """Rim grasp from above (approach -z of O), closing radially along x at a wall point.

    ``slope`` is dr/dz of the wall at the grasp height: the approach then runs down along
    the wall and the pads lie parallel to it. Vertical pads on a sloped (barrel) wall
    touch it at one pad's bottom corner and the other's top, and the squeeze tips the mug.
    ``axes_xy``: the rims' axes (GraspSpec.rim_axes_xy), default the one at ``centre_xy``.
    """
    origin = (centre_xy[0] + rim_x_m, centre_xy[1], rim_z_m)
    side = 1.0 if rim_x_m >= 0 else -1.0
    approach, closing = (-side * slope, 0.0, -1.0), (1.0, 0.0, side * slope)
    grasp = make_grasp(origin, approach, closing, wall_m, gp.rim_clearance_m, gp)
    axes = [list(centre_xy)] if axes_xy is None else [list(a) for a in axes_xy]
    if axes != [[0.0, 0.0]]:  # the footprint centre's is the default (GraspSpec)
        grasp.rim_axes_xy = [[float(v) for v in a] for a in axes]
    return grasp


def finger_points(grasp: GraspSpec) -> tuple[np.ndarray, np.ndarray]:
    """Pad centres in O (the two ends of the closing segment), each (3,)."""
    T = grasp.T_obj_grasp
    half = 0.5 * grasp.opening_m * T[:3, 1]
    return T[:3, 3] - half, T[:3, 3] + half


def material_along_closing(mesh: trimesh.Trimesh, grasp: GraspSpec, samples: int = 201) -> float:
    """Length (m) of the closing segment between the pads that lies inside the mesh."""
    a, b = finger_points(grasp)
    t = np.linspace(0.0, 1.0, samples)
    inside = mesh.contains(a[None] + t[:, None] * (b - a)[None])
    return float(inside[1:-1].sum()) * grasp.opening_m / (samples - 1)


def closes_across_material(mesh: trimesh.Trimesh, grasp: GraspSpec, min_material_m: float = 0.002) -> bool:
    """True if both pads start outside the mesh and material lies between them."""
    a, b = finger_points(grasp)
    if mesh.contains(np.stack([a, b])).any():
        return False
    return material_along_closing(mesh, grasp) >= min_material_m
