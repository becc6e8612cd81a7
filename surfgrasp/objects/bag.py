"""Bag / tote family: trapezoid-prism body with an arched strap in the xz plane.

Handle grasp (documented choice): the hand approaches from above (-z) onto the strap's
apex, in the strap's plane, and pinches the strap across its width (closing axis y). This
is the mug-handle grasp (approach toward the body in the handle plane, close across the
bar's width) turned 90 deg about y, which is what the handle surface model (trained on
mugs) transfers to. (A horizontal approach through the hole under the arch, closing
across the bar's thickness, let the bag slip off the fingertips in simulation.)
"""

from __future__ import annotations

import numpy as np

from . import collision as col
from .grasps import make_grasp
from .meshing import resample_polyline, tube, tube_rings, union
from .params import BagParams, CollisionParams, GraspParams, sample
from .spec import FamilyBuild

STRAP_SINK_M = 0.012  # strap feet reach this far into the body for a solid union


def make_bag(rng, p: BagParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """A watertight bag in O with a 'handle' grasp at the strap's apex."""
    h, wt, d = sample(rng, p.height_m), sample(rng, p.top_width_m), sample(rng, p.depth_m)
    wb = wt * sample(rng, p.bottom_width_ratio)
    corners = [
        (sx * w / 2, sy * d / 2, z) for w, z in ((wb, 0.0), (wt, h)) for sx in (-1, 1) for sy in (-1, 1)
    ]
    body = col.hull(np.array(corners))

    a = 0.5 * wt * sample(rng, p.handle_span_frac)
    rise = sample(rng, p.handle_rise_m)
    hn, hy = 0.5 * sample(rng, p.handle_thickness_m), 0.5 * sample(rng, p.handle_width_m)
    z0, bb = h - STRAP_SINK_M, rise + STRAP_SINK_M
    th = np.linspace(np.pi, 0.0, 400)
    path2 = resample_polyline(np.column_stack([a * np.cos(th), z0 + bb * np.sin(th)]), p.handle_path_points)
    path = np.column_stack([path2[:, 0], np.zeros(len(path2)), path2[:, 1]])
    rings = tube_rings(path, np.array([0.0, 1.0, 0.0]), hn, hy)
    mesh = union([body, tube(rings)])

    apex = (0.0, 0.0, h + rise)
    grasps = {"handle": make_grasp(apex, (0, 0, -1), (0, 1, 0), 2 * hy, gp.handle_clearance_m, gp)}
    size = {
        "height_m": h,
        "total_height_m": h + rise + hn,
        "top_width_m": wt,
        "bottom_width_m": wb,
        "depth_m": d,
        "handle_span_m": 2 * a,
        "handle_rise_m": rise,
        "handle_thickness_m": 2 * hn,
        "handle_width_m": 2 * hy,
        "hole_height_m": rise - hn,
    }
    return FamilyBuild(mesh, [body] + col.tube_segments(rings, cp), grasps, size)
