"""Bottle family: solid loft with round / rounded-square / elliptic body, shoulder, neck."""

from __future__ import annotations

import numpy as np

from . import collision as col
from .grasps import side_grasp
from .meshing import ring_solid
from .params import BottleParams, CollisionParams, GraspParams, choose, sample
from .spec import FamilyBuild

BOTTOM_BEVEL_M = 0.003  # rounded-off base edge
LIP_M = 0.0015  # radial lip at the mouth
SECTION_EXPONENT = {"round": 2.0, "elliptic": 2.0, "rounded_square": 4.0}


def section_radius(phi: np.ndarray, ax: float, ay: float, exponent: float) -> np.ndarray:
    """Polar radius (m) of a superellipse with half axes ax (x), ay (y)."""
    c, s = np.abs(np.cos(phi)) / ax, np.abs(np.sin(phi)) / ay
    return (c**exponent + s**exponent) ** (-1.0 / exponent)


def bottle_profile(h: float, z_sh: float, z_nk: float, r_neck: float):
    """Heights (L,) and weights (L,) blending body section (0) to round neck (1), plus
    the radial lip offsets (L,)."""
    z_body = np.linspace(BOTTOM_BEVEL_M, z_sh, 12)
    t = np.linspace(0.0, 1.0, 14)[1:]
    z_sho = z_sh + (z_nk - z_sh) * t
    w_sho = t * t * (3 - 2 * t)  # smoothstep: tangent-continuous shoulder
    z_top = np.array([h - 0.009, h - 0.008, h - 0.003, h - 0.002, h])
    z = np.concatenate([[0.0], z_body, z_sho, z_top])
    w = np.concatenate([[0.0], np.zeros(12), w_sho, np.ones(5)])
    lip = np.concatenate([np.zeros(26), [0.0, LIP_M, LIP_M, 0.0, -0.1 * r_neck]])
    return z, w, lip


def make_bottle(rng, p: BottleParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """A watertight solid bottle in O with a 'cylinder' side grasp below the shoulder."""
    h, ay = sample(rng, p.height_m), sample(rng, p.half_width_y_m)
    kind = choose(rng, p.sections)
    ax = ay if kind == "round" else ay * sample(rng, p.aspect_x)
    z_sh = h * sample(rng, p.shoulder_frac)
    z_nk = h * (1.0 - sample(rng, p.neck_frac))
    r_neck = min(sample(rng, p.neck_radius_m), 0.8 * ay)
    z, w, lip = bottle_profile(h, z_sh, z_nk, r_neck)
    phi = np.linspace(0.0, 2 * np.pi, p.ring_points, endpoint=False)
    body = section_radius(phi, ax, ay, SECTION_EXPONENT[kind])
    r = (1 - w[:, None]) * body[None] + w[:, None] * r_neck + lip[:, None]
    r[0] -= BOTTOM_BEVEL_M
    rings = np.stack([r * np.cos(phi), r * np.sin(phi), np.broadcast_to(z[:, None], r.shape)], -1)
    mesh = ring_solid(rings, np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, h]))
    groups = [slice(0, 13), slice(12, 17), slice(16, 21), slice(20, 26), slice(25, None)]
    parts = [col.hull(rings[g].reshape(-1, 3)) for g in groups]
    grasps = {"cylinder": side_grasp(2 * ax, 2 * ay, z_sh, gp)}
    size = {
        "height_m": h,
        "width_x_m": 2 * ax,
        "width_y_m": 2 * ay,
        "shoulder_z_m": z_sh,
        "neck_z_m": z_nk,
        "neck_radius_m": r_neck,
        "section_exponent": SECTION_EXPONENT[kind],
    }
    return FamilyBuild(mesh, parts, grasps, size)
