"""External meshes (OBJ/STL/PLY/GLB, ShapeNet layout) into the canonical frame O.

Every repair applied is reported in ``ObjectModel.repairs``; a remesh (voxel) is never
silent. Errors name the file and what is wrong with it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from .collision import convex_decompose
from .meshing import mesh_problems, union
from .spec import ObjectModel

SUPPORTED_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
SHAPENET_MESH = Path("models") / "model_normalized.obj"
FLAT_RATIO = 1e-6  # thinner than this fraction of its size a mesh encloses no volume
VOXELS_PER_EXTENT = 128  # voxel remesh resolution along the largest side
FOOTPRINT_BAND_M = 1e-3  # vertices this close to the lowest point form the footprint
FOOTPRINT_BAND_FRAC = 0.01  # ... or this fraction of the height, if larger


def resolve_path(path) -> Path:
    """The mesh file for a file path or a ShapeNet ``<synset>/<model_id>`` folder."""
    path = Path(path)
    if path.is_dir() and (path / SHAPENET_MESH).is_file():
        return path / SHAPENET_MESH
    if not path.is_file():
        raise FileNotFoundError(f"{path}: mesh file not found")
    if path.suffix.lower() not in SUPPORTED_SUFFIXES:
        raise ValueError(f"{path}: unsupported mesh format {path.suffix!r}; use one of {SUPPORTED_SUFFIXES}")
    return path


def read_mesh(path: Path) -> trimesh.Trimesh:
    """Raw triangles of a file (scenes flattened), unprocessed."""
    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise ValueError(f"{path}: unreadable or corrupt mesh file ({type(exc).__name__}: {exc})") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(f"{path}: mesh has no faces (empty or corrupt file)")
    return loaded


def repair(mesh: trimesh.Trimesh, path: Path, allow_remesh: bool = True) -> tuple[trimesh.Trimesh, list[str]]:
    """Make a mesh a single watertight solid; returns it and the repairs applied."""
    repairs = []
    mesh = mesh.copy()
    n_v = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) != n_v:
        repairs.append(f"merge_vertices({n_v}->{len(mesh.vertices)})")
    n_f = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces() & mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) != n_f:
        repairs.append(f"remove_degenerate_or_duplicate_faces({n_f - len(mesh.faces)})")
    ext = mesh.extents
    if len(mesh.faces) == 0 or ext.min() <= FLAT_RATIO * ext.max():
        raise ValueError(f"{path}: unrepairable mesh (flat or degenerate: extents {ext.tolist()})")
    if mesh_problems(mesh):
        mesh = _close_bodies(mesh, repairs)
    if mesh_problems(mesh) and allow_remesh:
        mesh = _voxel_remesh(mesh, repairs)
    problems = mesh_problems(mesh)
    if problems:
        raise ValueError(f"{path}: unrepairable mesh ({'; '.join(problems)}; tried {repairs})")
    return mesh, repairs


def cap_boundary_loops(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, int]:
    """Close every boundary loop with a fan around its centroid; returns (mesh, loops).

    trimesh's fill_holes only closes 3- and 4-edge holes; open tube ends (a handle pushed
    into a body) need general loops. The fan follows the loop's own edge direction, so
    the caps' winding agrees with their neighbours.
    """
    edges = mesh.edges_sorted
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = {tuple(e) for e in unique[counts == 1]}
    if not boundary:
        return mesh, 0
    nxt = {b: a for a, b in mesh.edges if (min(a, b), max(a, b)) in boundary}  # reversed: cap winding
    verts, faces, loops = list(mesh.vertices), list(mesh.faces), 0
    while nxt:
        start = min(nxt)
        loop = [start]
        while nxt.get(loop[-1], start) != start and len(loop) <= len(boundary):
            loop.append(nxt.pop(loop[-1]))
        nxt.pop(loop[-1], None)
        centre = len(verts)
        verts.append(np.mean([mesh.vertices[i] for i in loop], axis=0))
        faces.extend([a, b, centre] for a, b in zip(loop, loop[1:] + loop[:1]))
        loops += 1
    return trimesh.Trimesh(np.array(verts), np.array(faces), process=False), loops


def _close_bodies(mesh: trimesh.Trimesh, repairs: list[str]) -> trimesh.Trimesh:
    """Cap open boundary loops and fix normals per body, then union the bodies (manifold3d)."""
    bodies = mesh.split(only_watertight=False)
    for i, body in enumerate(bodies):
        if not body.is_watertight:
            bodies[i], loops = cap_boundary_loops(body)
            repairs.append(f"cap_boundary_loops(body {i}: {loops} loops)")
        trimesh.repair.fix_normals(bodies[i])
    repairs.append(f"fix_normals({len(bodies)} bodies)")
    closed = [b for b in bodies if b.is_watertight and b.volume > 0]
    if len(closed) != len(bodies):
        return trimesh.util.concatenate(bodies)
    if len(closed) == 1:
        return closed[0]
    repairs.append(f"manifold_union({len(closed)} bodies)")
    return union(closed)


def _voxel_remesh(mesh: trimesh.Trimesh, repairs: list[str]) -> trimesh.Trimesh:
    """Filled voxel grid + marching cubes (changes the surface by up to one voxel)."""
    pitch = float(mesh.extents.max()) / VOXELS_PER_EXTENT
    remeshed = mesh.voxelized(pitch).fill().marching_cubes
    remeshed.apply_transform(mesh.voxelized(pitch).transform)
    repairs.append(f"voxel_remesh(pitch={pitch:.6f} m)")
    return max(remeshed.split(only_watertight=False), key=lambda b: len(b.faces), default=remeshed)


def footprint_centre_xy(mesh: trimesh.Trimesh) -> np.ndarray:
    """(2,) centre of the bounding box of the vertices on the resting plane (lowest z)."""
    z = mesh.vertices[:, 2]
    band = max(FOOTPRINT_BAND_M, FOOTPRINT_BAND_FRAC * float(np.ptp(z)))
    foot = mesh.vertices[z <= z.min() + band, :2]
    return 0.5 * (foot.min(axis=0) + foot.max(axis=0))


def to_canonical(mesh: trimesh.Trimesh, scale: float | None, target_height_m: float | None,
                 y_up: bool, yaw_rad: float = 0.0) -> trimesh.Trimesh:
    """Rotate y-up to z-up if asked, yaw about +z, scale, then lowest point to z=0 and the
    footprint centre to the origin (a mug's handle does not shift its origin)."""
    if scale is not None and target_height_m is not None:
        raise ValueError("give scale or target_height_m, not both")
    mesh = mesh.copy()
    if y_up:
        mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    if yaw_rad:
        mesh.apply_transform(trimesh.transformations.rotation_matrix(yaw_rad, [0, 0, 1]))
    if target_height_m is not None:
        scale = target_height_m / float(mesh.extents[2])
    if scale is not None:
        mesh.apply_scale(scale)
    cx, cy = footprint_centre_xy(mesh)
    mesh.apply_translation([-cx, -cy, -mesh.bounds[0, 2]])
    return mesh


def load_external(path, *, scale: float | None = None, target_height_m: float | None = None,
                  y_up: bool = False, yaw_rad: float = 0.0, name: str | None = None,
                  allow_remesh: bool = True, vhacd_resolution: int = 200_000):
    """Load a mesh file into an ObjectModel in O (family 'external', seed -1, no grasps).

    ``scale`` multiplies file units into metres; ``target_height_m`` instead scales to a
    height. ``y_up`` rotates a y-up file (ShapeNet) so its up becomes +z; ``yaw_rad`` then
turns it about +z (e.g. -pi/2 puts pybullet_data's +y mug handle at +x). Collision parts
    come from V-HACD. Raises FileNotFoundError / ValueError naming the file.
    """
    file = resolve_path(path)
    raw = read_mesh(file)
    mesh, repairs = repair(raw, file, allow_remesh)
    mesh = to_canonical(mesh, scale, target_height_m, y_up, yaw_rad)
    parts = convex_decompose(mesh, resolution=vhacd_resolution)
    lo, hi = mesh.bounds
    size = {"extent_x_m": float(hi[0] - lo[0]), "extent_y_m": float(hi[1] - lo[1]),
            "extent_z_m": float(hi[2] - lo[2]), "height_m": float(hi[2] - lo[2])}
    default = file.parent.parent.name if file.name == SHAPENET_MESH.name else file.stem
    return ObjectModel(name=name or default, family="external", seed=-1, mesh=mesh,
                       collision_parts=parts, grasps={}, size=size, repairs=repairs)
