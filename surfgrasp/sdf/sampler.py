"""DeepSDF-style signed-distance samples from a watertight mesh (docs/method.md#training).

Signed distance is exact for the triangle mesh: Open3D's ``RaycastingScene`` gives the
closest-point distance and the sign by ray-parity voting (``sign_rays`` rays, odd).
Its sign is only meaningful for watertight, non-self-intersecting meshes, which is why
the sampler refuses anything else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from surfgrasp.artifacts import SdfSamples


@dataclass(frozen=True)
class SampleSpec:
    """What to sample; distances are scaled by the mesh's bounding radius like DeepSDF."""

    num_samples: int  # signed-distance samples
    near_fraction: float  # share perturbed around the surface (DeepSDF: 47/50)
    variance: float  # perturbation variance in unit-sphere units (DeepSDF: 0.0025)
    variance_scale: float  # multiplier on the variance for small local surfaces
    uniform_padding: float  # uniform samples fill the bounding sphere x (1 + padding)
    num_surface_points: int  # on-surface points with normals
    sign_rays: int  # odd number of rays voted for the sign


class MeshSdf:
    """Signed distance to a watertight triangle mesh, in the mesh's units."""

    def __init__(self, mesh: trimesh.Trimesh, sign_rays: int = 3):
        import open3d as o3d

        if len(mesh.faces) == 0:
            raise ValueError("mesh has no faces")
        if not mesh.is_watertight:
            raise ValueError("mesh is not watertight: ray-parity signs would be wrong")
        if sign_rays < 1 or sign_rays % 2 == 0:
            raise ValueError(f"sign_rays must be a positive odd number, got {sign_rays}")
        self._o3d = o3d
        self.sign_rays = sign_rays
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(
            o3d.core.Tensor(np.asarray(mesh.vertices, dtype=np.float32)),
            o3d.core.Tensor(np.asarray(mesh.faces, dtype=np.uint32)),
        )

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) query points -> (N,) float32 signed distances."""
        query = self._o3d.core.Tensor(np.ascontiguousarray(points, dtype=np.float32))
        return self.scene.compute_signed_distance(query, nsamples=self.sign_rays).numpy()


def unit_sphere_normalisation(mesh: trimesh.Trimesh) -> tuple[np.ndarray, float]:
    """Centre of the bounding box and the largest vertex distance from it (metres)."""
    center = mesh.bounds.mean(axis=0)
    radius = float(np.linalg.norm(mesh.vertices - center, axis=1).max())
    return center, radius


def _uniform_in_ball(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return direction * radius * rng.random(n)[:, None] ** (1.0 / 3.0)


def sample_sdf(mesh: trimesh.Trimesh, spec: SampleSpec, rng: np.random.Generator) -> SdfSamples:
    """Draw DeepSDF-style samples: near-surface at two scales, the rest uniform."""
    sdf_fn = MeshSdf(mesh, spec.sign_rays)
    center, radius = unit_sphere_normalisation(mesh)
    n_near = round(spec.num_samples * spec.near_fraction)
    n_uniform = spec.num_samples - n_near
    anchors, _ = trimesh.sample.sample_surface(mesh, n_near, seed=int(rng.integers(2**31)))
    std_wide = np.sqrt(spec.variance * spec.variance_scale) * radius
    std_tight = np.sqrt(spec.variance * spec.variance_scale / 10.0) * radius
    stds = np.where(np.arange(n_near) < n_near // 2, std_wide, std_tight)[:, None]
    near = anchors + rng.normal(size=anchors.shape) * stds
    uniform = center + _uniform_in_ball(rng, n_uniform, radius * (1.0 + spec.uniform_padding))
    points = np.concatenate([near, uniform]).astype(np.float32)
    surface, face_idx = trimesh.sample.sample_surface(
        mesh, spec.num_surface_points, seed=int(rng.integers(2**31))
    )
    return SdfSamples(
        points=points,
        sdf=sdf_fn(points).astype(np.float32),
        surface_points=surface.astype(np.float32),
        surface_normals=np.asarray(mesh.face_normals[face_idx], dtype=np.float32),
        norm_center=center.astype(np.float32),
        norm_scale=np.asarray(radius, dtype=np.float32),
    )
