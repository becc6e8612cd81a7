"""Synthetic defective meshes like real assets: many bodies, holes, flipped normals.

Real meshes from asset sets are rarely one closed solid: CAD exports give one body per
part (overlapping, some inside others), scans leave holes, and some bodies are wound
inside out. These generators make such meshes with known geometry (a mug with a handle
hole at +x), so the import can be tested and timed without downloading anything.
"""

from __future__ import annotations

import numpy as np
import trimesh

from .meshing import revolve, tube_rings

# A mug in metres: body radius / height, handle centreline (x0 attach radius, bulge).
MUG_RADIUS_M = 0.04
MUG_HEIGHT_M = 0.1
HANDLE_HOLE_X_M = 0.05  # the middle of the handle hole (wall at 0.04, handle from 0.059), mid height
HANDLE_HOLE_Z_M = 0.05


def _handle_path(n: int) -> np.ndarray:
    """(n, 3) centreline of a C handle in the xz plane, from inside the body wall out and back."""
    t = np.linspace(-np.pi / 2, np.pi / 2, n)
    return np.column_stack([0.035 + 0.03 * np.cos(t), np.zeros(n), 0.05 + 0.03 * np.sin(t)])


def _cup_shell(sections: int, levels: int) -> trimesh.Trimesh:
    """A closed cup (outer wall, rim, inner wall, floor) as one revolved solid."""
    z = np.linspace(0.0, MUG_HEIGHT_M, levels)
    zi = np.linspace(0.008, MUG_HEIGHT_M, levels)[::-1]
    profile = np.vstack(
        [
            np.column_stack([np.full(levels, MUG_RADIUS_M), z]),
            np.column_stack([np.full(levels, MUG_RADIUS_M - 0.004), zi]),
        ]
    )
    return revolve(profile, 0.0, 0.008, sections)


def many_bodies_mug(n_bodies: int = 200, seed: int = 0) -> trimesh.Trimesh:
    """A mug made of ``n_bodies`` overlapping closed pieces, some wound inside out.

    The wall is a ring of overlapping boxes, the floor a disc, the handle a chain of
    spheres; every piece is its own body, as in a CAD export. A fifth are inverted.
    """
    rng = np.random.default_rng(seed)
    n_handle = max(n_bodies // 5, 2)
    n_wall = n_bodies - n_handle - 1
    pieces = [trimesh.creation.cylinder(radius=MUG_RADIUS_M, height=0.008, sections=48)]
    pieces[0].apply_translation([0.0, 0.0, 0.004])
    rings = max(n_wall // 20, 1)
    per_ring = int(np.ceil(n_wall / rings))
    for i in range(n_wall):
        ring, k = divmod(i, per_ring)
        phi = 2 * np.pi * (k + 0.5 * (ring % 2)) / per_ring
        h = MUG_HEIGHT_M / rings
        box = trimesh.creation.box((0.005, 2.2 * np.pi * MUG_RADIUS_M / per_ring, h * 1.2))
        T = trimesh.transformations.rotation_matrix(phi, [0, 0, 1])
        T[:3, 3] = [
            (MUG_RADIUS_M - 0.0025) * np.cos(phi),
            (MUG_RADIUS_M - 0.0025) * np.sin(phi),
            h * (ring + 0.5),
        ]
        box.apply_transform(T)
        pieces.append(box)
    for p in _handle_path(n_handle):
        pieces.append(trimesh.creation.icosphere(subdivisions=1, radius=0.006).apply_translation(p))
    for i in rng.choice(len(pieces), size=len(pieces) // 5, replace=False):
        pieces[i].invert()
    return trimesh.util.concatenate(pieces)


def holey_mug(target_faces: int = 50_000, n_holes: int = 12, seed: int = 0) -> trimesh.Trimesh:
    """A ~``target_faces`` mug of several bodies with holes and flipped patches.

    The cup is a fine revolved solid split into strips along texture-style seams (duplicated
    vertices), with ``n_holes`` small patches of faces removed and every third strip wound
    inside out; the handle is an open tube whose ends poke into the wall; a few loose
    fragments float inside the cup's wall.
    """
    rng = np.random.default_rng(seed)
    sections = int(np.sqrt(target_faces / 2.5))  # cup ~2 s^2 faces, handle ~s^2 / 2
    cup = _cup_shell(sections, sections // 2)
    rings = tube_rings(_handle_path(sections), np.array([0.0, 1.0, 0.0]), 0.006, 0.008, points=sections // 4)
    k = rings.shape[1]
    idx = np.arange(rings.shape[0] * k).reshape(-1, k)
    nxt = np.roll(idx, -1, axis=1)
    quads = np.vstack(
        [
            np.stack([idx[:-1], nxt[:-1], nxt[1:]], -1).reshape(-1, 3),
            np.stack([idx[:-1], nxt[1:], idx[1:]], -1).reshape(-1, 3),
        ]
    )
    handle = trimesh.Trimesh(rings.reshape(-1, 3), quads, process=False)
    if handle.volume < 0:
        handle.invert()
    handle.invert()  # inside out, as some exporters write it
    centres = cup.triangles_center
    keep = np.ones(len(cup.faces), dtype=bool)
    for c in centres[rng.choice(len(centres), size=n_holes, replace=False)]:
        keep &= np.linalg.norm(centres - c, axis=1) > 0.002
    angle = np.arctan2(centres[:, 1], centres[:, 0])
    strip = ((angle + np.pi) / (2 * np.pi) * 6).astype(int) % 6
    strips = []
    for s in range(6):
        part = trimesh.Trimesh(cup.vertices, cup.faces[keep & (strip == s)], process=False)
        part.remove_unreferenced_vertices()
        if s % 3 == 0:
            part.invert()
        strips.append(part)
    debris = [
        trimesh.creation.box((0.001, 0.001, 0.001)).apply_translation([MUG_RADIUS_M - 0.002, 0, z])
        for z in (0.02, 0.05, 0.08)
    ]
    return trimesh.util.concatenate([*strips, handle, *debris])
