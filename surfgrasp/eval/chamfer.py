"""Two-way Chamfer distance between surfaces (DeepSDF's definition).

``chamfer(A, B) = mean_a min_b |a - b|^2 + mean_b min_a |a - b|^2``: the SUM of the two
MEAN SQUARED nearest-neighbour distances, in the squared length unit of the inputs (here
unit-sphere units^2; Table 1 reports it x 1e3, "x 1e-3"). Surfaces are compared through
points drawn uniformly by area on each mesh.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree

CHAMFER_DEFINITION = (
    "mean_a min_b |a-b|^2 + mean_b min_a |a-b|^2 on points drawn by area on each mesh, "
    "unit-sphere units^2, reported x 1e3 (DeepSDF)"
)


def chamfer_points(a: np.ndarray, b: np.ndarray) -> float:
    """Two-way Chamfer of point sets a (N, 3) and b (M, 3): sum of mean squared NN distances."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != 3 or b.shape[1] != 3 or not len(a) or not len(b):
        raise ValueError(f"chamfer_points expects non-empty (N, 3) and (M, 3), got {a.shape} and {b.shape}")
    d_ab, _ = cKDTree(b).query(a)
    d_ba, _ = cKDTree(a).query(b)
    return float(np.mean(d_ab**2) + np.mean(d_ba**2))


def surface_sample(mesh: trimesh.Trimesh, n: int, seed: int) -> np.ndarray:
    """n points (n, 3) uniformly by area on ``mesh`` (its own units and frame), seeded."""
    points, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(points)


def chamfer_meshes(a: trimesh.Trimesh, b: trimesh.Trimesh, n: int, seed: int) -> float:
    """Two-way Chamfer of two meshes (same frame and units) on n surface points each."""
    return chamfer_points(surface_sample(a, n, seed), surface_sample(b, n, seed + 1))
