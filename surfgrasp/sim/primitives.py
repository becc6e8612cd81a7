"""Analytic test objects built from convex primitives (for sim tests and benchmarks).

The real object families live in surfgrasp.objects; these are small known answers.
All geometry is in the object frame O: footprint centre at the origin, bottom at z=0.
"""

import itertools

import numpy as np
import trimesh

from surfgrasp.sim.poses import trans
from surfgrasp.sim.scene import SimObject


def box_object(size_m: tuple[float, float, float] = (0.06, 0.08, 0.10)) -> SimObject:
    """A solid box with full extents size_m (x, y, z), resting on z=0."""
    box = trimesh.creation.box(extents=size_m, transform=trans(0, 0, size_m[2] / 2))
    return SimObject(box, [box.copy()], name="box")


def _ring_segments(r_in: float, r_out: float, z0: float, z1: float, n: int) -> list:
    """n convex wedge prisms forming a ring wall between radii r_in and r_out."""
    parts = []
    for i in range(n):
        a = np.linspace(2 * np.pi * i / n, 2 * np.pi * (i + 1) / n, 3)
        pts = [(r * np.cos(t), r * np.sin(t), z) for r in (r_in, r_out) for t in a for z in (z0, z1)]
        parts.append(trimesh.convex.convex_hull(np.array(pts)))
    return parts


def simple_mug(
    radius_m: float = 0.035,
    height_m: float = 0.09,
    wall_m: float = 0.006,
    handle_radius_m: float = 0.03,
    handle_standoff_m: float = 0.005,
    handle_thick_m: float = 0.012,
    wall_segments: int = 16,
    handle_segments: int = 7,
) -> SimObject:
    """A mug: open cylinder wall + bottom disc + a half-ring handle toward +x in the xz
    plane, centred handle_standoff_m outside the wall axis-line at x = radius_m; the hole
    lies between the handle arc and the wall around y=0. The outer handle bar is at
    x = radius_m + handle_standoff_m + handle_radius_m, z = height_m / 2."""
    parts = _ring_segments(radius_m - wall_m, radius_m, 0.0, height_m, wall_segments)
    parts.append(
        trimesh.creation.cylinder(
            radius=radius_m - wall_m * 0.5, height=wall_m, transform=trans(0, 0, wall_m / 2), sections=24
        )
    )
    centre = np.array([radius_m + handle_standoff_m, 0.0, height_m / 2])
    # A little past +-90 deg so the arc ends reach into the wall.
    angles = np.linspace(-0.6 * np.pi, 0.6 * np.pi, handle_segments + 1)
    h = handle_thick_m / 2
    for a0, a1 in itertools.pairwise(angles):
        ends = [centre + handle_radius_m * np.array([np.cos(a), 0, np.sin(a)]) for a in (a0, a1)]
        # Square cross-section prism between two arc points (slightly overlapping neighbours).
        pts = [
            e + d * np.array([np.cos(a), 0, np.sin(a)]) + np.array([0, s, 0])
            for e, a in zip(ends, (a0, a1))
            for d in (-h, h)
            for s in (-h, h)
        ]
        parts.append(trimesh.convex.convex_hull(np.array(pts)))
    mesh = trimesh.util.concatenate(parts)
    return SimObject(mesh, parts, name="simple_mug")
