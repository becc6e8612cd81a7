"""Subsampling a surface cloud to the encoder's input size (``ndf.model.cloud_sampling``)."""

from __future__ import annotations

import numpy as np
import open3d as o3d


def fps_subsamples(points: np.ndarray, n: int, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` farthest-point subsamples (count, n, 3) of a cloud (N, 3), each from a random
    start point (Open3D); a cloud of at most ``n`` points is returned whole, ``count`` times."""
    points = np.asarray(points, np.float64)
    if len(points) <= n:
        return np.repeat(points[None], count, axis=0)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    starts = rng.integers(len(points), size=count)
    return np.stack([np.asarray(pc.farthest_point_down_sample(n, start_index=int(i)).points) for i in starts])
