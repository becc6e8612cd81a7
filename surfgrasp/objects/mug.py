"""Mug family: hollow revolved body (straight / tapered / barrel) with a handle at +x
(round, D-shaped, square or ear-shaped: :func:`handle_path`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import collision as col
from .grasps import make_grasp, rim_grasp
from .meshing import hollow_shell, resample_polyline, revolve, tube, tube_rings
from .params import CollisionParams, GraspParams, MugParams, choose, sample
from .spec import FamilyBuild

BOTTOM_BEVEL_M = 0.002  # small chamfer so the footprint edge is not a knife edge
TABLE_MARGIN_M = 0.005  # handle keeps this far from the table and from the rim
CAVITY_OVERSHOOT_M = 0.01  # cavity cutter pokes above the rim to avoid coplanar faces
EAR_LEAN = 0.25  # ear handle: relative growth of the reach per unit of sin(angle) above mid-height
HANDLE_SHAPES = ("round", "d", "square", "ear")


@dataclass(frozen=True)
class Body:
    """Sampled axisymmetric cup body; radii are outer radii in metres."""

    height: float
    radius: float
    profile: str
    taper: float
    bulge: float
    wall: float
    bottom: float

    def r(self, z):
        """Outer radius (m) at height z (m)."""
        z = np.asarray(z, dtype=np.float64)
        if self.profile == "tapered":
            return self.radius + self.taper * (z / self.height - 0.5)
        if self.profile == "barrel":
            return self.radius + self.bulge * (np.sin(np.pi * z / self.height) - 0.5)
        return np.full_like(z, self.radius)


def sample_body(rng, p: MugParams) -> Body:
    """Draw a body from the mug ranges."""
    return Body(
        sample(rng, p.height_m),
        sample(rng, p.radius_m),
        choose(rng, p.profiles),
        sample(rng, p.taper_m),
        sample(rng, p.bulge_m),
        sample(rng, p.wall_thickness_m),
        sample(rng, p.bottom_thickness_m),
    )


def body_solids(b: Body, sections: int):
    """(outer solid, cavity cutter) of a cup body."""
    z = np.linspace(BOTTOM_BEVEL_M, b.height, 25)
    outer = np.vstack([[b.r(0.0) - BOTTOM_BEVEL_M, 0.0], np.column_stack([b.r(z), z])])
    zc = np.linspace(b.bottom, b.height, 25)
    top = b.height + CAVITY_OVERSHOOT_M
    inner = np.vstack([np.column_stack([b.r(zc) - b.wall, zc]), [b.r(b.height) - b.wall, top]])
    return revolve(outer, 0.0, b.height, sections), revolve(inner, b.bottom, top, sections)


def handle_path(shape: str, x0: float, a: float, zc: float, hb: float) -> np.ndarray:
    """Dense centreline (N, 2) of (x, z), top attach -> bottom attach, bulging to +x.

    ``x0`` is the attach x, ``a`` the reach beyond it at mid-height ``zc``, ``hb`` the half
    span in z. Shapes: ``round`` (a half ellipse), ``d`` and ``square`` (straight bar with
    soft or tight corners) and ``ear`` (a teacup's ear: the ellipse's reach grows by
    ``EAR_LEAN`` toward the top and shrinks toward the bottom, so the loop is widest above
    the middle and the bar leans). Every shape passes through (x0 + a, zc): the hole is the
    same width there, where the expert grasp pinches the bar.
    """
    if shape not in HANDLE_SHAPES:
        raise ValueError(f"handle shape {shape!r}; allowed: {', '.join(HANDLE_SHAPES)}")
    th = np.linspace(np.pi / 2, -np.pi / 2, 200)
    if shape == "round":
        return np.column_stack([x0 + a * np.cos(th), zc + hb * np.sin(th)])
    if shape == "ear":
        return np.column_stack([x0 + a * np.cos(th) * (1.0 + EAR_LEAN * np.sin(th)), zc + hb * np.sin(th)])
    rc = (0.7 if shape == "d" else 0.35) * min(a, hb)  # corner radius: D soft, square tight
    arc = np.linspace(np.pi / 2, 0.0, 50)
    top = np.column_stack([x0 + a - rc + rc * np.cos(arc), zc + hb - rc + rc * np.sin(arc)])
    bot = np.column_stack([top[::-1, 0], 2 * zc - top[::-1, 1]])
    return np.vstack([[x0, zc + hb], top, bot, [x0, zc - hb]])


def make_mug(rng, p: MugParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """A watertight mug in O with 'handle' and 'rim' grasps (see module docs)."""
    b = sample_body(rng, p)
    shape = choose(rng, p.handle_shapes)
    hn, hy = 0.5 * sample(rng, p.handle_thickness_m), 0.5 * sample(rng, p.handle_width_m)
    gap = sample(rng, p.handle_gap_m)
    zc = sample(rng, p.handle_center_frac) * b.height
    hb = min(
        0.5 * sample(rng, p.handle_span_m), b.height - TABLE_MARGIN_M - hn - zc, zc - TABLE_MARGIN_M - hn
    )
    z_top, z_bot = zc + hb, zc - hb
    x0 = float(max(b.r(z_top), b.r(z_bot)))
    x_bar = float(b.r(zc)) + gap + hn  # bar centre: the hole is exactly `gap` wide at zc
    dense = handle_path(shape, x0, x_bar - x0, zc, hb)
    dense = np.vstack([[b.r(z_top) - 0.5 * b.wall, z_top], dense, [b.r(z_bot) - 0.5 * b.wall, z_bot]])
    path2 = resample_polyline(dense, p.handle_path_points)
    path = np.column_stack([path2[:, 0], np.zeros(len(path2)), path2[:, 1]])
    rings = tube_rings(path, np.array([0.0, 1.0, 0.0]), hn, hy)

    outer, cavity = body_solids(b, p.angular_sections)
    mesh = hollow_shell(outer, cavity, [tube(rings)])
    parts = cup_parts(b, cp) + col.tube_segments(rings, cp)

    rim_z = b.height - gp.rim_depth_m
    grasps = {
        # Radial approach onto the outer bar, pinching it across its width (y). A
        # tangential approach through the hole puts the Panda palm (20 cm wide, 3.75 cm
        # behind G) into any mug wider than 7.5 cm, and the inner finger's corners catch
        # the handle's curved arcs; this grasp touches only the bar.
        "handle": make_grasp((x_bar, 0.0, zc), (-1, 0, 0), (0, 1, 0), 2 * hy, gp.handle_clearance_m, gp),
        "rim": rim_grasp(
            -(float(b.r(rim_z)) - 0.5 * b.wall),
            rim_z,
            b.wall,
            gp,
            slope=float(b.r(rim_z + 1e-4) - b.r(rim_z - 1e-4)) / 2e-4,
        ),
    }
    size = {
        "height_m": b.height,
        "radius_m": b.radius,
        "wall_thickness_m": b.wall,
        "bottom_thickness_m": b.bottom,
        "handle_gap_m": gap,
        "handle_thickness_m": 2 * hn,
        "handle_width_m": 2 * hy,
        "handle_span_m": 2 * hb,
        "handle_center_z_m": zc,
        "handle_bar_x_m": x_bar,
    }
    return FamilyBuild(mesh, parts, grasps, size)


def cup_parts(b: Body, cp: CollisionParams, centre_xy=(0.0, 0.0)) -> list:
    """Convex parts of a cup body: wall wedges plus a bottom disc; the cavity stays empty."""
    if (
        getattr(b, "profile", "") == "straight"
    ):  # slabs of a straight wall are one wedge: 4x fewer parts, faster sim
        cp = replace(cp, wall_slabs=1)
    z = np.linspace(b.bottom, b.height, 4 * cp.wall_slabs + 1)
    wall = col.wall_wedges(z, b.r(z), b.r(z) - b.wall, cp, centre_xy)
    phi = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    ring0 = col.circle_points(float(b.r(0.0)) - BOTTOM_BEVEL_M, 0.0, phi, centre_xy)
    ring1 = col.circle_points(float(b.r(b.bottom)), b.bottom, phi, centre_xy)
    return wall + [col.hull(np.vstack([ring0, ring1]))]
