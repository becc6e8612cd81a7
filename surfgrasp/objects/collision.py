"""Convex collision parts for PyBullet.

Generated objects get parts built from their own primitives (wall wedges, discs, tube
segments) so concave regions (a cup's inside, a handle hole) stay empty. External meshes
fall back to V-HACD via ``convex_decompose``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh

from .params import CollisionParams


def hull(points: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of points (N, 3) as a watertight mesh."""
    return trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))


def wall_wedges(z_levels: np.ndarray, r_outer: np.ndarray, r_inner: np.ndarray,
                cp: CollisionParams, centre_xy=(0.0, 0.0)) -> list[trimesh.Trimesh]:
    """Wedges of an axisymmetric wall, sectors x slabs; radii sampled at ``z_levels`` (L,).

    Each wedge is the hull of the inner and outer wall points over one angular sector and
    one height slab, so the cavity inside the inner radius stays open (up to chord error).
    """
    parts = []
    phis = np.linspace(0.0, 2 * np.pi, cp.wall_sectors + 1)
    slabs = np.array_split(np.arange(len(z_levels)), cp.wall_slabs)
    for i in range(cp.wall_sectors):
        phi = np.linspace(phis[i], phis[i + 1], 3)
        for j, sl in enumerate(slabs):
            sl = np.append(sl, sl[-1] + 1) if j < len(slabs) - 1 else sl
            pts = [circle_points(r, z, phi, centre_xy) for r, z in
                   zip(np.concatenate([r_outer[sl], r_inner[sl]]), np.tile(z_levels[sl], 2))]
            parts.append(hull(np.vstack(pts)))
    return parts


def disc(radius_m: float, z0: float, z1: float, sections: int = 32, centre_xy=(0.0, 0.0)) -> trimesh.Trimesh:
    """Convex disc (prism) of a radius between heights z0 and z1."""
    phi = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    return hull(np.vstack([circle_points(radius_m, z0, phi, centre_xy), circle_points(radius_m, z1, phi, centre_xy)]))


def tube_segments(rings: np.ndarray, cp: CollisionParams) -> list[trimesh.Trimesh]:
    """Chain of hulls over consecutive groups of cross-section rings (P, K, 3)."""
    bounds = np.linspace(0, len(rings) - 1, cp.tube_segments + 1).round().astype(int)
    return [hull(rings[a:b + 1].reshape(-1, 3)) for a, b in zip(bounds[:-1], bounds[1:])]


def points_in_parts(parts: list[trimesh.Trimesh], points: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """(N,) bool: is each point inside (or within tol of) any convex part."""
    points = np.atleast_2d(points)
    inside = np.zeros(len(points), dtype=bool)
    for part in parts:
        d = np.einsum("pfk,fk->pf", points[:, None, :] - part.triangles[None, :, 0, :], part.face_normals)
        inside |= np.all(d <= tol, axis=1)
    return inside


def convex_decompose(mesh: trimesh.Trimesh, *, resolution: int = 200_000, concavity: float = 0.0025,
                     max_hulls: int = 32) -> list[trimesh.Trimesh]:
    """V-HACD decomposition (pybullet.vhacd) into convex hulls, through a temp dir.

    Parameters follow pybullet.vhacd: voxel ``resolution``, max ``concavity`` (relative,
    after V-HACD's internal normalisation) and the hull cap ``max_hulls`` (largest kept).
    A resolution of 200k keeps pybullet_data's mug cavity empty; 50k-100k fill ~20% of it.
    """
    import pybullet

    with tempfile.TemporaryDirectory(prefix="surfgrasp_vhacd_") as tmp:
        src, dst, log = (os.path.join(tmp, n) for n in ("in.obj", "out.obj", "log.txt"))
        mesh.export(src)
        with _stdout_to(log + ".stdout"):  # V-HACD prints progress bars on the C stdout
            pybullet.vhacd(src, dst, log, resolution=resolution, concavity=concavity,
                           maxNumVerticesPerCH=64, minVolumePerCH=1e-7)
        parts = _read_obj_groups(Path(dst))
    if not parts:
        raise RuntimeError("V-HACD produced no convex parts")
    parts.sort(key=lambda p: -p.volume)
    return parts[:max_hulls]


@contextlib.contextmanager
def _stdout_to(path: str):
    """Redirect file descriptor 1 (C-level stdout) to a file for the duration."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(path, "wb") as sink:
            os.dup2(sink.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _read_obj_groups(path: Path) -> list[trimesh.Trimesh]:
    """Each 'o' group of a V-HACD OBJ as a convex hull of its vertices."""
    verts, groups = [], []
    for line in path.read_text().splitlines():
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "o":
            groups.append([])
        elif tok[0] == "v":
            verts.append([float(t) for t in tok[1:4]])
        elif tok[0] == "f":
            if not groups:
                groups.append([])
            groups[-1].extend(int(t.split("/")[0]) - 1 for t in tok[1:])
    verts = np.asarray(verts)
    return [hull(verts[np.unique(g)]) for g in groups if len(np.unique(g)) >= 4]


def circle_points(r: float, z: float, phi: np.ndarray, centre_xy=(0.0, 0.0)) -> np.ndarray:
    """(len(phi), 3) points of a horizontal circle of radius r at height z."""
    return np.column_stack([centre_xy[0] + r * np.cos(phi), centre_xy[1] + r * np.sin(phi), np.full(len(phi), z)])
