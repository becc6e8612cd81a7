"""Headphones family, lying flat (stable pose): two hollow ear cups with their open side
up, centred at x = +-d, joined by a flat headband arc in the horizontal plane that bulges
toward +y and rests on the table (z = 0). The cups' rims carry the 'rim' grasp
("earphones-rim" in the paper; docs/method.md#evaluation), taken on the +x cup's outer (+x) side.
"""

from __future__ import annotations

import numpy as np

from . import collision as col
from .grasps import rim_grasp
from .meshing import difference, resample_polyline, tube, tube_rings, union
from .mug import Body, body_solids, cup_parts
from .params import CollisionParams, GraspParams, HeadphonesParams, sample
from .spec import FamilyBuild


def band_path(d: float, reach: float, start_radius: float, z: float, points: int) -> np.ndarray:
    """Headband centreline (P, 3): half ellipse x = d cos t, y = reach sin t, trimmed to
    begin and end ``start_radius`` from the cup centres (inside the cup walls)."""
    th = np.linspace(0.0, np.pi, 2000)
    xy = np.column_stack([d * np.cos(th), reach * np.sin(th)])
    keep = (np.linalg.norm(xy - [d, 0], axis=1) >= start_radius) & (
        np.linalg.norm(xy + [d, 0], axis=1) >= start_radius
    )
    xy = resample_polyline(xy[keep], points)
    return np.column_stack([xy, np.full(len(xy), z)])


def make_headphones(rng, p: HeadphonesParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """Watertight headphones in O (see module docs for the pose)."""
    rc, hc = sample(rng, p.cup_radius_m), sample(rng, p.cup_height_m)
    cup = Body(hc, rc, "straight", 0.0, 0.0, sample(rng, p.cup_wall_m), sample(rng, p.cup_bottom_m))
    d, reach = 0.5 * sample(rng, p.cup_distance_m), sample(rng, p.band_reach_m)
    hn, hz = 0.5 * sample(rng, p.band_thickness_m), 0.5 * sample(rng, p.band_height_m)
    rings = tube_rings(
        band_path(d, reach, rc - 0.5 * cup.wall, hz, p.band_path_points), np.array([0.0, 0.0, 1.0]), hn, hz
    )
    outer, cavity = body_solids(cup, p.angular_sections)
    shift = [np.array([sx * d, 0.0, 0.0]) for sx in (1, -1)]
    outers = [outer.copy().apply_translation(s) for s in shift]
    cavities = [cavity.copy().apply_translation(s) for s in shift]
    mesh = difference(union(outers + [tube(rings)]), cavities)

    parts = cup_parts(cup, cp, (d, 0.0)) + cup_parts(cup, cp, (-d, 0.0)) + col.tube_segments(rings, cp)
    rim_z = hc - gp.rim_depth_m
    # both ear cups' rims are the part; the grasp sits on the +x one
    grasp = rim_grasp(
        rc - 0.5 * cup.wall, rim_z, cup.wall, gp, centre_xy=(d, 0.0), axes_xy=[(d, 0.0), (-d, 0.0)]
    )
    grasps = {"rim": grasp}
    size = {
        "cup_radius_m": rc,
        "cup_height_m": hc,
        "cup_wall_m": cup.wall,
        "cup_bottom_m": cup.bottom,
        "cup_distance_m": 2 * d,
        "band_reach_m": reach,
        "band_thickness_m": 2 * hn,
        "band_height_m": 2 * hz,
        "height_m": hc,
    }
    return FamilyBuild(mesh, parts, grasps, size)
