"""Meshes from a trained SDF: marching cubes of a shape code's SDF on a grid in frame A."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
import trimesh

from surfgrasp.models.local_surface import LocalSurfaceModel

# Grid points per network call: bounds memory (B x P x hidden activations) on small machines.
_CHUNK = 65_536

SdfFn = Callable[[np.ndarray], np.ndarray]


def grid_points(half_extent: float, resolution: int) -> np.ndarray:
    """(R^3, 3) vertices of a cubic grid over [-half_extent, half_extent]^3, 'ij' order."""
    axis = np.linspace(-half_extent, half_extent, resolution)
    return np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)


def marching_cubes_mesh(sdf_fn: SdfFn, half_extent: float, resolution: int) -> trimesh.Trimesh:
    """Zero level set of ``sdf_fn`` (points (P, 3) -> sdf (P,), same units) on a grid.

    Returns the mesh in the grid's frame and units; an empty mesh when the SDF does not
    change sign on the grid (nothing to reconstruct).
    """
    from skimage.measure import marching_cubes

    values = sdf_fn(grid_points(half_extent, resolution)).reshape((resolution,) * 3)
    if values.min() >= 0.0 or values.max() <= 0.0:
        return trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    spacing = 2.0 * half_extent / (resolution - 1)
    verts, faces, _, _ = marching_cubes(values, level=0.0, spacing=(spacing,) * 3)
    # skimage's default winding (gradient "descent") already gives outward normals for a
    # field that is negative inside, so the mesh has positive volume.
    return trimesh.Trimesh(verts - half_extent, faces, process=False)


def model_sdf_fn(model: LocalSurfaceModel, code: torch.Tensor, sphere_radius: float) -> SdfFn:
    """SDF of one shape code (code_dim,) at points in A [model units], cut to a ball.

    Outside the region its training samples covered (at most the training sphere around
    A's origin) the network extrapolates: intersecting with the ball of radius
    ``sphere_radius``, ``max(sdf, |x| - r)``, keeps spurious surfaces there out of the
    reconstruction.
    """
    model.eval()
    with torch.no_grad():
        params = model.decode_code(code.reshape(1, -1).float())

    def fn(points: np.ndarray) -> np.ndarray:
        out = []
        with torch.no_grad():
            for start in range(0, len(points), _CHUNK):
                x = torch.as_tensor(points[start : start + _CHUNK], dtype=torch.float32)[None]
                out.append(model.query(params, x)[0].numpy())
        sdf = np.concatenate(out)
        return np.maximum(sdf, np.linalg.norm(points, axis=1) - sphere_radius)

    return fn
