"""Repair a raw mesh into one watertight solid, choosing the repair per body and defect.

A real asset is a soup of bodies: closed parts (some inside out, some inside others), open
shells with holes, loose fragments. Each body gets the cheapest repair that closes it:

- closed and consistently wound: only its orientation is checked (inverted if its volume
  is negative);
- open but manifold and consistently wound: each boundary loop is capped with a fan;
- anything else (inconsistent winding, non-manifold edges, a cap that did not close it):
  MeshFix (pymeshfix), which reorients, removes self-intersections and fills holes;
- only a body that MeshFix cannot close is voxel-remeshed (the last resort, reported).

Closed bodies are then unioned by manifold3d in one batch; disjoint fragments much
smaller than the largest solid are dropped (reported). Meshes above a face limit are
decimated first (fast-simplification), so every later step has a bounded cost. Every
repair and the time of each step are recorded in an ``ImportReport``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import trimesh

from .import_config import RepairConfig
from .meshing import MIN_FACE_AREA_M2, mesh_problems

FLAT_RATIO = 1e-6  # thinner than this fraction of its size a mesh encloses no volume
NONMANIFOLD_MAX_FRACTION = 0.05  # faces on edges of more than two faces dropped (and capped), at most
MESHFIX_MIN_AREA_KEPT = 0.5  # a MeshFix result with less of the body's area is rejected (remesh instead)


@dataclass
class ImportReport:
    """What the import did to one mesh: repairs in order and seconds per step."""

    repairs: list[str] = field(default_factory=list)
    times_s: dict[str, float] = field(default_factory=dict)
    faces_in: int = 0
    bodies_in: int = 0
    faces_out: int = 0
    collision: dict = field(default_factory=dict)  # method, parameters and part count

    def timed(self, step: str):
        """Context manager adding the seconds spent in a block to ``times_s[step]``."""
        return _Timer(self.times_s, step)

    def to_json(self, times: bool = True) -> dict:
        """JSON-ready; ``times=False`` leaves out the seconds (meta.json stays byte-deterministic)."""
        out = {
            "repairs": list(self.repairs),
            "faces_in": self.faces_in,
            "bodies_in": self.bodies_in,
            "faces_out": self.faces_out,
            "collision": dict(self.collision),
        }
        if times:
            out["times_s"] = {k: round(v, 4) for k, v in self.times_s.items()}
        return out


class _Timer:
    def __init__(self, times: dict[str, float], step: str) -> None:
        self.times, self.step = times, step

    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        self.times[self.step] = self.times.get(self.step, 0.0) + time.perf_counter() - self.t0


def repair_mesh(mesh: trimesh.Trimesh, name: str, cfg: RepairConfig, report: ImportReport) -> trimesh.Trimesh:
    """One watertight, consistently wound, positive-volume single solid from ``mesh``.

    ``name`` (the file) starts every error message. Raises ValueError if the mesh is
    flat, empty, several separate objects, or cannot be closed.
    """
    report.faces_in = len(mesh.faces)
    with report.timed("clean"):
        mesh = _clean(mesh, name, report)
    if len(mesh.faces) > cfg.max_faces:
        with report.timed("decimate"):
            mesh = decimate(mesh, cfg.max_faces, report)
    with report.timed("split"):
        bodies = mesh.split(only_watertight=False)
    report.bodies_in = len(bodies)
    with report.timed("close_bodies"):
        closed = [c for i, b in enumerate(bodies) if (c := close_body(b, i, cfg, report)) is not None]
    if not closed:
        raise ValueError(f"{name}: unrepairable mesh (no body could be closed; tried {report.repairs})")
    with report.timed("union"):
        solid = closed[0] if len(closed) == 1 else union_bodies(closed, report)
        solid = keep_main_solid(solid, name, cfg, report)
    problems = mesh_problems(solid)
    if problems:
        raise ValueError(f"{name}: unrepairable mesh ({'; '.join(problems)}; tried {report.repairs})")
    report.faces_out = len(solid.faces)
    return solid


def _clean(mesh: trimesh.Trimesh, name: str, report: ImportReport) -> trimesh.Trimesh:
    """Merge duplicated vertices (texture / normal seams) and drop degenerate or duplicate faces."""
    mesh = trimesh.Trimesh(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces), process=False)
    n_v = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) != n_v:
        report.repairs.append(f"merge_vertices({n_v}->{len(mesh.vertices)})")
    n_f = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces() & mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) != n_f:
        report.repairs.append(f"remove_degenerate_or_duplicate_faces({n_f - len(mesh.faces)})")
    ext = mesh.extents if len(mesh.faces) else np.zeros(3)
    if len(mesh.faces) == 0 or ext.min() <= FLAT_RATIO * ext.max():
        raise ValueError(f"{name}: unrepairable mesh (flat or degenerate: extents {ext.tolist()})")
    return mesh


def decimate(mesh: trimesh.Trimesh, max_faces: int, report: ImportReport) -> trimesh.Trimesh:
    """Quadric decimation (fast-simplification) to at most ``max_faces`` faces."""
    import fast_simplification

    n = len(mesh.faces)
    v, f = fast_simplification.simplify(
        np.asarray(mesh.vertices, dtype=np.float64),
        np.asarray(mesh.faces, dtype=np.int64),
        target_reduction=1.0 - max_faces / n,
    )
    out = trimesh.Trimesh(v, f, process=False)
    out.merge_vertices()
    out.update_faces(out.nondegenerate_faces() & out.unique_faces())
    out.remove_unreferenced_vertices()
    report.repairs.append(f"decimate({n}->{len(out.faces)} faces)")
    return out


def decimate_closed(mesh: trimesh.Trimesh, max_faces: int, report: ImportReport) -> trimesh.Trimesh:
    """Decimate a closed mesh, keeping it closed: MeshFix mends what the collapses broke;
    if that fails too, the mesh stays as it was (reported)."""
    out = decimate(mesh, max_faces, report)
    if out.is_watertight and out.is_winding_consistent:
        return out
    fixed = meshfix(out)
    if fixed is not None and fixed.body_count == 1:
        report.repairs.append("meshfix(after decimate)")
        if fixed.volume < 0:
            fixed.invert()
        return fixed
    report.repairs.append("undo_decimate(it opened the mesh)")
    return mesh


def close_body(
    body: trimesh.Trimesh, index: int, cfg: RepairConfig, report: ImportReport
) -> trimesh.Trimesh | None:
    """The body as a closed, outward-wound solid, by the cheapest repair that works.

    None for a body that encloses no volume even after repair (a stray sheet or edge).
    """
    if len(body.faces) < 4:
        report.repairs.append(f"drop_sliver(body {index}: {len(body.faces)} faces)")
        return None
    if body.is_watertight and body.is_winding_consistent:
        return _orient(body, index, report)
    open_body, dropped = body, 0
    if not _is_manifold(body):
        # a few faces on an edge shared by more than two (a fin, a doubled seam): drop them and
        # cap the holes they leave, as for any open body
        open_body, dropped = drop_nonmanifold_faces(body)
    if _is_manifold(open_body) and open_body.is_winding_consistent:
        capped, loops = cap_boundary_loops(open_body)
        # A slit (a loop enclosing no area) caps into zero-area faces: MeshFix zips those.
        if capped.is_watertight and capped.is_winding_consistent and not _has_degenerate(capped):
            if dropped:
                report.repairs.append(f"drop_nonmanifold_faces(body {index}: {dropped})")
            report.repairs.append(f"cap_boundary_loops(body {index}: {loops} loops)")
            return _orient(capped, index, report)
    fixed = meshfix(body)
    if fixed is not None and fixed.area < MESHFIX_MIN_AREA_KEPT * body.area:
        # MeshFix closes by keeping what it can close: most of a body lost is no repair
        report.repairs.append(
            f"meshfix_rejected(body {index}: kept {fixed.area / body.area:.0%} of the area)"
        )
        fixed = None
    if fixed is not None:
        report.repairs.append(f"meshfix(body {index}: {len(body.faces)}->{len(fixed.faces)} faces)")
        return _orient(fixed, index, report)
    if not cfg.allow_remesh:
        report.repairs.append(f"unclosed(body {index})")
        return None
    remeshed = voxel_remesh(body, cfg.voxels_per_extent, index, report)
    return _orient(remeshed, index, report) if remeshed is not None else None


def _orient(body: trimesh.Trimesh, index: int, report: ImportReport) -> trimesh.Trimesh | None:
    volume = body.volume
    if abs(volume) <= 0.0:
        report.repairs.append(f"drop_zero_volume(body {index})")
        return None
    if volume < 0:
        body = body.copy()
        body.invert()
        report.repairs.append(f"invert(body {index})")
    return body


def _has_degenerate(mesh: trimesh.Trimesh) -> bool:
    return bool(np.any(mesh.area_faces < MIN_FACE_AREA_M2))


def _is_manifold(mesh: trimesh.Trimesh) -> bool:
    """Every edge has at most two faces (boundary edges have one)."""
    _, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    return bool(np.all(counts <= 2))


def drop_nonmanifold_faces(
    mesh: trimesh.Trimesh, max_fraction: float = NONMANIFOLD_MAX_FRACTION
) -> tuple[trimesh.Trimesh, int]:
    """The mesh without the faces on edges shared by more than two faces, and how many were
    dropped; the mesh itself (0) when that would be more than ``max_fraction`` of its faces."""
    edges = mesh.edges_sorted
    _, inverse, counts = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    bad = np.zeros(len(mesh.faces), dtype=bool)
    bad[mesh.edges_face[counts[inverse] > 2]] = True
    if not bad.any() or bad.sum() > max_fraction * len(mesh.faces):
        return mesh, 0
    out = mesh.copy()
    out.update_faces(~bad)
    out.remove_unreferenced_vertices()
    return out, int(bad.sum())


def cap_boundary_loops(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, int]:
    """Close every boundary loop with a fan around its centroid; returns (mesh, loops).

    trimesh's fill_holes only closes 3- and 4-edge holes; open tube ends (a handle pushed
    into a body) need general loops. The fan follows the loop's own edge direction, so
    the caps' winding agrees with their neighbours (the mesh must be consistently wound).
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


def meshfix(body: trimesh.Trimesh) -> trimesh.Trimesh | None:
    """MeshFix's repair of one body (holes, orientation, self-intersections); None if still open."""
    import pymeshfix

    with _quiet_stderr():  # MeshFix prints "could not fix everything" on C stderr; the result is checked
        v, f = pymeshfix.clean_from_arrays(
            np.ascontiguousarray(body.vertices, dtype=np.float64),
            np.ascontiguousarray(body.faces, dtype=np.int32),
        )
    if len(f) < 4:
        return None
    fixed = trimesh.Trimesh(v, f, process=False)
    closed = fixed.is_watertight and fixed.is_winding_consistent and not _has_degenerate(fixed)
    return fixed if closed else None


@contextlib.contextmanager
def _quiet_stderr():
    """Send file descriptor 2 (C-level stderr) to /dev/null for the duration."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as sink:
            os.dup2(sink.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def voxel_remesh_pieces(
    body: trimesh.Trimesh, voxels_per_extent: int, index: int, report: ImportReport
) -> list[trimesh.Trimesh]:
    """Filled voxel grid + marching cubes (moves the surface by up to one voxel): its closed
    pieces of non-zero volume, largest first."""
    pitch = float(body.extents.max()) / voxels_per_extent
    grid = body.voxelized(pitch).fill()
    remeshed = grid.marching_cubes
    remeshed.apply_transform(grid.transform)
    what = f"body {index}" if index >= 0 else "touching solids"
    report.repairs.append(f"voxel_remesh({what}: pitch={pitch:.6f} m)")
    pieces = [p for p in remeshed.split(only_watertight=True) if abs(p.volume) > 0]
    return sorted(pieces, key=lambda p: -abs(p.volume))


def voxel_remesh(
    body: trimesh.Trimesh, voxels_per_extent: int, index: int, report: ImportReport
) -> trimesh.Trimesh | None:
    """The largest piece of :func:`voxel_remesh_pieces` (one body's remesh)."""
    pieces = voxel_remesh_pieces(body, voxels_per_extent, index, report)
    return pieces[0] if pieces else None


def union_bodies(bodies: list[trimesh.Trimesh], report: ImportReport) -> trimesh.Trimesh:
    """Boolean union of closed bodies in one manifold3d batch (overlaps and inner bodies vanish)."""
    import manifold3d

    solids = [
        manifold3d.Manifold(
            manifold3d.Mesh(np.asarray(b.vertices, dtype=np.float32), np.asarray(b.faces, dtype=np.uint32))
        )
        for b in bodies
    ]
    out = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add).to_mesh()
    report.repairs.append(f"manifold_union({len(bodies)} bodies)")
    return trimesh.Trimesh(
        np.asarray(out.vert_properties[:, :3], dtype=np.float64),
        np.asarray(out.tri_verts, dtype=np.int64),
        process=False,
    )


def keep_main_solid(
    solid: trimesh.Trimesh, name: str, cfg: RepairConfig, report: ImportReport
) -> trimesh.Trimesh:
    """Drop disjoint fragments much smaller than the largest solid.

    Several large solids left (parts that only touch, e.g. a handle flush against a body)
    are joined by a voxel remesh when allowed (a voxel bridges gaps below its size); a
    mesh that is still several objects is rejected.
    """
    pieces = solid.split(only_watertight=False)
    if len(pieces) <= 1:
        return solid
    volumes = np.array([abs(p.volume) for p in pieces])
    keep = volumes >= cfg.min_body_fraction * volumes.max()
    dropped = float(volumes[~keep].sum() / volumes.sum())
    if keep.sum() > 1 and cfg.allow_remesh:
        remeshed = voxel_remesh_pieces(
            trimesh.util.concatenate([p for p, k in zip(pieces, keep) if k]),
            cfg.voxels_per_extent,
            -1,
            report,
        )
        # joined only if one solid comes out: solids a voxel does not bridge (a part that
        # floats apart from the rest) stay several objects, never silently dropped
        large = [p for p in remeshed if abs(p.volume) >= cfg.min_body_fraction * abs(remeshed[0].volume)]
        joined = remeshed[0] if len(large) == 1 else None
        if (
            joined is not None
            and joined.is_watertight
            and abs(joined.volume) >= (1 - dropped) * volumes.sum() * 0.9
        ):
            if len(joined.faces) > cfg.max_faces:
                joined = decimate_closed(joined, cfg.max_faces, report)
            pieces, volumes = [joined], np.array([abs(joined.volume)])
            keep = np.array([True])
    if keep.sum() > 1 or dropped > cfg.max_dropped_fraction:
        fractions = np.sort(volumes / volumes.sum())[::-1][:5].round(3).tolist()
        raise ValueError(
            f"{name}: {len(volumes)} separate solids after repair (volume fractions {fractions}); "
            f"one object per file is allowed"
        )
    if (~keep).any():
        report.repairs.append(
            f"drop_fragments({int((~keep).sum())} of {len(keep)}, {dropped:.2%} of the volume)"
        )
    return pieces[int(np.argmax(volumes))]
