"""Part-correctness of a grasp: is it on the part its Table 3 row asks for?

A lift counts only when the grasp holds the row's part (docs/method.md#evaluation): a rim
grasp that lifts a mug is no handle grasp. Each surface type declares its part region
(``SimConfig.parts``, a :class:`~surfgrasp.sim.config.PartRegion`), built from the object's
own expert grasp of that surface (its meta.json):

- ``pose`` (a handle): the grasp centre within ``position_tol_m`` of the expert grasp's and
  its rotation within ``angle_tol_deg`` of the expert's;
- ``rim``: the same, against the expert grasp turned about the rim's axis to the grasp's
  azimuth (a rim is rotationally symmetric; GraspSpec.rim_axes_xy names the axes, the
  expert grasp's own first; on another rim the expert grasp is carried to its axis);
- ``side`` (a cylinder): the approach and the closing axis within ``angle_tol_deg`` of
  horizontal and the grasp centre between ``height_fracs`` of the object's height.

A parallel-jaw grasp turned by 180 deg about its approach axis is the same grasp, so
rotations are compared up to that turn. Every pose is in the object frame O.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from surfgrasp.artifacts import GraspSpec
from surfgrasp.sim.config import PartKind, PartRegion

# the hand's symmetry: a turn by pi about the approach axis z of G swaps the fingers
FLIP_Z = np.diag([-1.0, -1.0, 1.0])


def rotation_error_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle (deg) between two gripper rotations, up to the hand's 180 deg turn about z."""
    return float(min(np.degrees(Rotation.from_matrix(R_a.T @ R).magnitude()) for R in (R_b, R_b @ FLIP_Z)))


def _near_pose(region: PartRegion, T_O_G: np.ndarray, T_expert: np.ndarray) -> bool:
    dist = float(np.linalg.norm(T_O_G[:3, 3] - T_expert[:3, 3]))
    return dist <= float(region.position_tol_m or 0.0) and (
        rotation_error_deg(T_expert[:3, :3], T_O_G[:3, :3]) <= region.angle_tol_deg
    )


def turned_about(T: np.ndarray, axis_xy, angle_rad: float) -> np.ndarray:
    """The pose T turned by ``angle_rad`` about the vertical line through ``axis_xy``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    R = np.eye(4)
    R[:2, :2] = [[c, -s], [s, c]]
    shift = np.eye(4)
    shift[:2, 3] = axis_xy
    return shift @ R @ np.linalg.inv(shift) @ T


def _azimuth(p: np.ndarray, axis_xy) -> float:
    return float(np.arctan2(p[1] - axis_xy[1], p[0] - axis_xy[0]))


def on_part(region: PartRegion, T_O_G: np.ndarray, expert: GraspSpec | None, height_m: float) -> bool:
    """Whether the grasp ``T_O_G`` lies in ``region`` of an object whose expert grasp of the
    surface is ``expert`` (needed by ``pose`` and ``rim``) and whose height is ``height_m``."""
    T_O_G = np.asarray(T_O_G, dtype=np.float64)
    kind = PartKind(region.kind)
    if kind is PartKind.side:
        approach, closing = T_O_G[:3, 2], T_O_G[:3, 1]
        tilt = max(np.degrees(np.arcsin(min(1.0, abs(float(v[2]))))) for v in (approach, closing))
        lo, hi = region.height_fracs or (0.0, 1.0)
        return bool(tilt <= region.angle_tol_deg and lo * height_m <= T_O_G[2, 3] <= hi * height_m)
    if expert is None:
        raise ValueError(f"a {kind.value} part region needs the object's expert grasp of the surface")
    T_e = expert.T_obj_grasp
    if kind is PartKind.pose:
        return _near_pose(region, T_O_G, T_e)
    axes = np.asarray(expert.rim_axes_xy or [[0.0, 0.0]], dtype=np.float64)
    for axis in axes:  # the expert grasp carried to each rim (the first axis is its own), turned
        T_k = T_e.copy()
        T_k[:2, 3] += axis - axes[0]
        T_k = turned_about(T_k, axis, _azimuth(T_O_G[:3, 3], axis) - _azimuth(T_k[:3, 3], axis))
        if _near_pose(region, T_O_G, T_k):
            return True
    return False


def object_on_part(regions: dict[str, PartRegion], surface: str, T_O_G: np.ndarray, obj) -> bool:
    """:func:`on_part` for an ObjectModel ``obj`` (its expert grasps and mesh) and a
    surface type. ValueError names the surface when ``regions`` declares no region for it,
    and the object when its meta.json has no expert grasp the region needs."""
    region = regions.get(surface)
    if region is None:
        raise ValueError(
            f"sim.parts: no part region for surface '{surface}' (declared: {sorted(regions)}); "
            "declare one, or set sim.check_parts=false"
        )
    expert = obj.grasps.get(surface)
    if expert is None and PartKind(region.kind) is not PartKind.side:
        raise ValueError(
            f"object {obj.name}: no expert '{surface}' grasp in its meta.json, which the "
            f"'{surface}' part check needs"
        )
    return on_part(region, T_O_G, expert, float(obj.mesh.bounds[1][2]))
