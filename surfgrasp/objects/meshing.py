"""Watertight mesh building blocks: ring lofts, revolved profiles, swept tubes, booleans.

Every solid here is a stack of closed rings capped by two poles, which is a genus-0
closed surface by construction; booleans go through manifold3d.
"""

from __future__ import annotations

import numpy as np
import trimesh

MIN_FACE_AREA_M2 = 1e-12  # below this a triangle counts as degenerate (1 um^2)


def ring_solid(rings: np.ndarray, pole_start: np.ndarray, pole_end: np.ndarray) -> trimesh.Trimesh:
    """Closed solid from rings (M, K, 3) joined in order and capped by two pole vertices.

    The poles may lie in the plane of the first / last ring (flat fan caps). Winding is
    fixed afterwards so that the volume is positive.
    """
    rings = np.asarray(rings, dtype=np.float64)
    m, k, _ = rings.shape
    verts = np.vstack([pole_start[None], rings.reshape(-1, 3), pole_end[None]])
    idx = np.arange(m * k).reshape(m, k) + 1
    nxt = np.roll(idx, -1, axis=1)
    fan_start = np.column_stack([np.zeros(k, int), nxt[0], idx[0]])
    end = m * k + 1
    fan_end = np.column_stack([np.full(k, end), idx[-1], nxt[-1]])
    a, b, c, d = idx[:-1], nxt[:-1], idx[1:], nxt[1:]
    quads = np.vstack([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    mesh = trimesh.Trimesh(verts, np.vstack([fan_start, quads, fan_end]), process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def revolve(profile_rz: np.ndarray, z_start: float, z_end: float, sections: int) -> trimesh.Trimesh:
    """Solid of revolution about +z of a profile (N, 2) of (radius, z) points with r > 0.

    The profile runs from the axis point (0, z_start) to the axis point (0, z_end); those
    two are not included in ``profile_rz``.
    """
    phi = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    r, z = profile_rz[:, 0:1], profile_rz[:, 1:2]
    rings = np.stack([r * np.cos(phi), r * np.sin(phi), np.broadcast_to(z, r.shape[:1] + phi.shape)], -1)
    return ring_solid(rings, np.array([0.0, 0.0, z_start]), np.array([0.0, 0.0, z_end]))


def resample_polyline(points: np.ndarray, n: int) -> np.ndarray:
    """n points evenly spaced by arc length along a polyline (P, D)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, points[:, i]) for i in range(points.shape[1])])


def tube_rings(
    path: np.ndarray,
    plane_normal: np.ndarray,
    half_in_plane: float,
    half_out_of_plane: float,
    points: int = 16,
    exponent: float = 2.5,
) -> np.ndarray:
    """Cross-section rings (P, K, 3) along a planar path (P, 3).

    The section is a superellipse with half axes ``half_in_plane`` (in the path plane,
    normal to the path) and ``half_out_of_plane`` (along ``plane_normal``).
    """
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    binormal = np.broadcast_to(plane_normal / np.linalg.norm(plane_normal), path.shape)
    normal = np.cross(binormal, tangent)
    phi = np.linspace(0.0, 2 * np.pi, points, endpoint=False)
    c, s = np.cos(phi), np.sin(phi)
    u = np.sign(c) * np.abs(c) ** (2.0 / exponent) * half_in_plane
    v = np.sign(s) * np.abs(s) ** (2.0 / exponent) * half_out_of_plane
    return path[:, None, :] + normal[:, None, :] * u[None, :, None] + binormal[:, None, :] * v[None, :, None]


def tube(rings: np.ndarray) -> trimesh.Trimesh:
    """Closed tube from cross-section rings, capped flat at both ends."""
    return ring_solid(rings, rings[0].mean(axis=0), rings[-1].mean(axis=0))


def union(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Boolean union through manifold3d."""
    return trimesh.boolean.union(meshes, engine="manifold")


def difference(base: trimesh.Trimesh, cutters: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Boolean difference base minus all cutters through manifold3d."""
    return trimesh.boolean.difference([base, *cutters], engine="manifold")


def hollow_shell(
    outer: trimesh.Trimesh, cavity: trimesh.Trimesh, extras: list[trimesh.Trimesh] = ()
) -> trimesh.Trimesh:
    """(outer + extras) - cavity: attachments that poke into the cavity are cut away."""
    solid = union([outer, *extras]) if extras else outer
    return difference(solid, [cavity])


def mesh_problems(mesh: trimesh.Trimesh) -> list[str]:
    """Reasons why a mesh is not a clean single solid (empty list if it is one)."""
    problems = []
    if len(mesh.faces) == 0:
        return ["no faces"]
    if not mesh.is_watertight:
        problems.append("not watertight")
    if not mesh.is_winding_consistent:
        problems.append("inconsistent winding")
    if mesh.is_watertight and mesh.volume <= 0:
        problems.append(f"non-positive volume {mesh.volume:.3g}")
    if mesh.body_count != 1:
        problems.append(f"{mesh.body_count} bodies")
    if np.any(mesh.area_faces < MIN_FACE_AREA_M2):
        problems.append(f"{int(np.sum(mesh.area_faces < MIN_FACE_AREA_M2))} degenerate faces")
    return problems


def clean_boolean_output(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Drop degenerate slivers a boolean may leave, keeping the mesh closed."""
    if np.any(mesh.area_faces < MIN_FACE_AREA_M2):
        mesh = mesh.copy()
        mesh.merge_vertices(digits_vertex=9)
        mesh.update_faces(mesh.nondegenerate_faces(height=1e-9))
        mesh.remove_unreferenced_vertices()
    return mesh
