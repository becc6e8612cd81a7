"""Point clouds as transfer inputs: loading, validation and the object-level features
(centroid, table height, size) that place candidate frames and the baselines' frames.

All clouds are (N, 3) in the world frame W, metres, z up (the table is horizontal).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class CloudError(ValueError):
    """A point cloud that cannot be used for transfer (empty, NaN, too large, unreadable)."""


@dataclass(frozen=True)
class CloudFeatures:
    """Yaw-invariant features of an upright object's cloud (metres, frame W)."""

    centroid_xy: np.ndarray  # (2,) mean of the points' x, y
    bottom_z: float  # lowest point: the resting plane
    height: float  # top - bottom
    radial_size: float  # a high quantile of horizontal distances from the centroid


def cloud_features(points: np.ndarray, quantile: float = 0.95) -> CloudFeatures:
    """Features of a cloud (N, 3); the centroid is used because it does not depend on yaw."""
    c = points[:, :2].mean(0)
    z = points[:, 2]
    r = np.linalg.norm(points[:, :2] - c, axis=1)
    return CloudFeatures(
        c.astype(np.float64), float(z.min()), float(z.max() - z.min()), float(np.quantile(r, quantile))
    )


def check_cloud(points: np.ndarray, max_points: int, source: str = "cloud") -> np.ndarray:
    """(N, 3) float64 copy of a usable cloud, or CloudError saying what is wrong."""
    pts = np.asarray(points)
    if pts.dtype.kind not in "iuf":  # strings, objects, complex or bools are not coordinates
        raise CloudError(f"{source}: expected real-valued coordinates, got dtype {pts.dtype}")
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise CloudError(f"{source}: expected an (N, 3) array of points, got shape {pts.shape}")
    if len(pts) == 0:
        raise CloudError(f"{source}: the point cloud is empty")
    _check_count(source, len(pts), max_points)
    if not np.all(np.isfinite(pts)):
        bad = int((~np.isfinite(pts).all(1)).sum())
        raise CloudError(f"{source}: {bad} points are NaN or infinite")
    if len(pts) < 10:
        raise CloudError(f"{source}: only {len(pts)} points; at least 10 are needed")
    return pts.astype(np.float64)


def read_cloud(path: Path, max_points: int | None = None) -> np.ndarray:
    """Points (N, 3) from a PLY, PCD (open3d) or NPY file (metres, world frame).

    With ``max_points``, a file whose header announces more points is refused before its
    points are read, so an oversized file never fills the memory.
    """
    path = Path(path)
    if not path.is_file():
        raise CloudError(f"{path}: no such file")
    if not os.access(path, os.R_OK):
        raise CloudError(f"{path}: file is not readable (permission denied)")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        try:
            header = np.load(path, mmap_mode="r", allow_pickle=False)  # reads the header only
        except (ValueError, OSError) as err:
            raise CloudError(f"{path}: not a readable .npy array ({err})") from err
        _check_count(path, len(header) if header.ndim else 0, max_points)
        return np.array(header)  # read into memory now
    if suffix in (".ply", ".pcd"):
        import open3d as o3d

        # open3d returns an empty cloud (and prints to stdout) on junk: check the header first.
        if not _looks_like(path, suffix):
            raise CloudError(f"{path}: not a readable {suffix[1:].upper()} point cloud")
        _check_count(path, _header_count(path, suffix), max_points)
        return np.asarray(o3d.io.read_point_cloud(path).points)
    raise CloudError(f"{path}: unsupported point-cloud format '{suffix}' (use .ply, .pcd or .npy)")


def _check_count(source: str | Path, count: int | None, max_points: int | None) -> None:
    if max_points is not None and count is not None and count > max_points:
        raise CloudError(
            f"{source}: {count:,} points exceed the limit of {max_points:,} "
            "(downsample the cloud, e.g. a 3 mm voxel grid, or raise --max-points)"
        )


def _header_count(path: Path, suffix: str) -> int | None:
    """The point count a PLY ('element vertex N') or PCD ('POINTS N') header announces."""
    key = b"element vertex" if suffix == ".ply" else b"points"
    with open(path, "rb") as f:
        for _ in range(64):  # headers are short; stop at the data
            line = f.readline()
            if not line:
                break
            words = line.strip().lower()
            if words.startswith(key):
                try:
                    return int(words[len(key) :].split()[0])
                except (ValueError, IndexError):
                    return None
            if words.startswith((b"end_header", b"data")):
                break
    return None


def _looks_like(path: Path, suffix: str) -> bool:
    """Whether the file starts like a PLY/PCD header."""
    head = path.read_bytes()[:64].lower()
    return head.startswith(b"ply") if suffix == ".ply" else (b"pcd" in head or head.startswith(b"#"))
