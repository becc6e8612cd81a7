"""Convex collision parts for PyBullet.

Generated objects get parts built from their own primitives (wall wedges, discs, tube
segments) so concave regions (a cup's inside, a handle hole) stay empty. External meshes
are decomposed by ``convex_decompose`` (V-HACD or CoACD, chosen in the config).
"""

from __future__ import annotations

import atexit
import contextlib
import itertools
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from .import_config import DECOMPOSITION_METHODS, DecompositionConfig
from .params import CollisionParams


def hull(points: np.ndarray) -> trimesh.Trimesh:
    """Convex hull of points (N, 3) as a watertight mesh."""
    return trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))


def wall_wedges(
    z_levels: np.ndarray, r_outer: np.ndarray, r_inner: np.ndarray, cp: CollisionParams, centre_xy=(0.0, 0.0)
) -> list[trimesh.Trimesh]:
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
            pts = [
                circle_points(r, z, phi, centre_xy)
                for r, z in zip(np.concatenate([r_outer[sl], r_inner[sl]]), np.tile(z_levels[sl], 2))
            ]
            parts.append(hull(np.vstack(pts)))
    return parts


def disc(radius_m: float, z0: float, z1: float, sections: int = 32, centre_xy=(0.0, 0.0)) -> trimesh.Trimesh:
    """Convex disc (prism) of a radius between heights z0 and z1."""
    phi = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    return hull(
        np.vstack([circle_points(radius_m, z0, phi, centre_xy), circle_points(radius_m, z1, phi, centre_xy)])
    )


def tube_segments(rings: np.ndarray, cp: CollisionParams) -> list[trimesh.Trimesh]:
    """Chain of hulls over consecutive groups of cross-section rings (P, K, 3)."""
    bounds = np.linspace(0, len(rings) - 1, cp.tube_segments + 1).round().astype(int)
    return [hull(rings[a : b + 1].reshape(-1, 3)) for a, b in itertools.pairwise(bounds)]


def points_in_parts(parts: list[trimesh.Trimesh], points: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """(N,) bool: is each point inside (or within tol of) any convex part."""
    points = np.atleast_2d(points)
    inside = np.zeros(len(points), dtype=bool)
    for part in parts:
        d = np.einsum("pfk,fk->pf", points[:, None, :] - part.triangles[None, :, 0, :], part.face_normals)
        inside |= np.all(d <= tol, axis=1)
    return inside


def convex_decompose(mesh: trimesh.Trimesh, cfg: DecompositionConfig | None = None) -> list[trimesh.Trimesh]:
    """Convex hulls approximating a closed mesh (largest first, at most ``cfg.max_parts``)."""
    cfg = cfg or DecompositionConfig()
    if cfg.method == "vhacd":
        parts = vhacd(mesh, cfg.vhacd_resolution, cfg.vhacd_concavity)
    elif cfg.method == "coacd":
        parts = coacd_parts(mesh, cfg.coacd_threshold, cfg.coacd_preprocess_resolution, cfg.max_parts)
    else:
        raise ValueError(f"decomposition method {cfg.method!r}: use one of {DECOMPOSITION_METHODS}")
    if not parts:
        raise RuntimeError(f"{cfg.method} produced no convex parts")
    parts.sort(key=lambda p: -p.volume)
    return parts[: cfg.max_parts]


def coacd_parts(
    mesh: trimesh.Trimesh, threshold: float, preprocess_resolution: int, max_parts: int
) -> list[trimesh.Trimesh]:
    """CoACD (collision-aware, keeps concave features such as holes open) into convex hulls."""
    import coacd

    coacd.set_log_level("error")
    hulls = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)),
        threshold=threshold,
        preprocess_resolution=preprocess_resolution,
        max_convex_hull=max_parts,
        seed=0,
    )
    return [hull(v) for v, _ in hulls if len(v) >= 4]


def vhacd(mesh: trimesh.Trimesh, resolution: int, concavity: float) -> list[trimesh.Trimesh]:
    """pybullet.vhacd into convex hulls, through files in this process's scratch folder.

    Parameters follow pybullet.vhacd: voxel ``resolution`` and max ``concavity``.
    """
    import pybullet

    with scratch_dir() as tmp:
        src, dst, log = (str(tmp / n) for n in ("in.obj", "out.obj", "log.txt"))
        mesh.export(src)
        with _stdout_to(log + ".stdout"):  # V-HACD prints progress bars on the C stdout
            pybullet.vhacd(
                src,
                dst,
                log,
                resolution=resolution,
                concavity=concavity,
                maxNumVerticesPerCH=64,
                minVolumePerCH=1e-7,
            )
        return _read_obj_groups(Path(dst))


SCRATCH_PREFIX = "surfgrasp_vhacd_"
LEGACY_SCRATCH_AGE_S = 3600.0  # no V-HACD call runs this long


@contextlib.contextmanager
def scratch_dir():
    """A fresh folder under this process's scratch root, removed on exit.

    The root ``<tmp>/surfgrasp_vhacd_<pid>`` is removed once empty (and at interpreter
    exit); what a crash or a kill leaves is removed when any process next makes its root.
    """
    root = _scratch_root()
    path = Path(tempfile.mkdtemp(dir=root))
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)
        with contextlib.suppress(OSError):  # left only while another call of this process uses it
            root.rmdir()


_ROOT: list[Path] = []


def _scratch_root() -> Path:
    if _ROOT and _ROOT[0].is_dir():
        return _ROOT[0]
    base = Path(tempfile.gettempdir())
    remove_stale_scratch(base)
    root = base / f"{SCRATCH_PREFIX}{os.getpid()}"
    root.mkdir(exist_ok=True)
    if not _ROOT:
        atexit.register(shutil.rmtree, root, True)
    _ROOT[:] = [root]
    return root


def remove_stale_scratch(base: Path) -> list[Path]:
    """Remove ``surfgrasp_vhacd_*`` folders in ``base`` whose owner process is gone.

    Folders named by a live pid are kept; unnamed ones (the former per-call
    ``TemporaryDirectory`` names, left by crashes) once they are older than
    ``LEGACY_SCRATCH_AGE_S``, so a run of older code is not disturbed. Returns what was removed.
    """
    removed = []
    for path in base.glob(f"{SCRATCH_PREFIX}*"):
        suffix = path.name[len(SCRATCH_PREFIX) :]
        if suffix.isdigit() and _pid_alive(int(suffix)):
            continue
        if not suffix.isdigit() and time.time() - path.stat().st_mtime < LEGACY_SCRATCH_AGE_S:
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else
        return True
    return True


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
    return np.column_stack(
        [centre_xy[0] + r * np.cos(phi), centre_xy[1] + r * np.sin(phi), np.full(len(phi), z)]
    )
