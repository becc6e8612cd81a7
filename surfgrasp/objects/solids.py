"""Convex-ish solid families: can, box, and the primitives of the cylinder model."""

from __future__ import annotations

import numpy as np
import trimesh

from . import collision as col
from .grasps import side_grasp
from .meshing import revolve
from .params import (
    BoxParams,
    CanParams,
    CollisionParams,
    GraspParams,
    PrimCuboidParams,
    PrimCylinderParams,
    sample,
)
from .spec import FamilyBuild

CAN_BEVEL_M = 0.003  # rounded base edge
CAN_NECK_M = 0.0015  # the rim sits this far inside the body radius
CAN_RIM_WIDTH_M = 0.002  # radial width of the raised top rim


def make_can(rng, p: CanParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """Solid can in O: bevelled base, slight neck, raised rim around a recessed lid."""
    h, r, rim = sample(rng, p.height_m), sample(rng, p.radius_m), sample(rng, p.rim_height_m)
    rn = r - CAN_NECK_M
    prof = np.array(
        [
            [r - CAN_BEVEL_M, 0.0],
            [r, CAN_BEVEL_M],
            [r, h - 0.006],
            [rn, h - 0.003],
            [rn, h],
            [rn - CAN_RIM_WIDTH_M, h],
            [rn - CAN_RIM_WIDTH_M, h - rim],
        ]
    )
    mesh = revolve(prof, 0.0, h - rim, p.angular_sections)
    grasps = {"cylinder": side_grasp(2 * r, 2 * r, h, gp)}
    size = {"height_m": h, "radius_m": r, "width_x_m": 2 * r, "width_y_m": 2 * r, "rim_height_m": rim}
    return FamilyBuild(mesh, [col.hull(mesh.vertices)], grasps, size)


def _cuboid(sx: float, sy: float, h: float, gp: GraspParams) -> FamilyBuild:
    mesh = trimesh.creation.box(
        extents=(sx, sy, h), transform=trimesh.transformations.translation_matrix((0, 0, h / 2))
    )
    grasps = {"cylinder": side_grasp(sx, sy, h, gp)}
    size = {"height_m": h, "width_x_m": sx, "width_y_m": sy}
    return FamilyBuild(mesh, [mesh.copy()], grasps, size)


def make_box(rng, p: BoxParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """Cuboid box in O, thin along y (the side grasp closes along y)."""
    return _cuboid(sample(rng, p.size_x_m), sample(rng, p.size_y_m), sample(rng, p.height_m), gp)


def make_prim_cuboid(rng, p: PrimCuboidParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """Primitive cuboid for training the cylinder surface model."""
    return _cuboid(sample(rng, p.size_x_m), sample(rng, p.size_y_m), sample(rng, p.height_m), gp)


def make_prim_cylinder(rng, p: PrimCylinderParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """Primitive upright cylinder for training the cylinder surface model."""
    r, h = sample(rng, p.radius_m), sample(rng, p.height_m)
    prof = np.array([[r, 0.0], [r, h]])
    mesh = revolve(prof, 0.0, h, p.angular_sections)
    grasps = {"cylinder": side_grasp(2 * r, 2 * r, h, gp)}
    size = {"height_m": h, "radius_m": r, "width_x_m": 2 * r, "width_y_m": 2 * r}
    return FamilyBuild(mesh, [mesh.copy()], grasps, size)
