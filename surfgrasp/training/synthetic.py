"""Analytic local surface for tests and benchmarks: a handle-like torus arc with a bump.

The shape (model units) is a torus of major radius 0.35 and tube radius 0.1 in the xz
plane (axis +y) whose tube top passes through the origin, united with a small sphere
that breaks its symmetries. ``sample_shapes`` returns its SDF samples seen under given
rigid transforms ``T_D_canon``: a self-aligning model with shape 0 (identity) as anchor
should learn ``H_i = T_A_D = inv(T_i)``.
"""

from __future__ import annotations

import numpy as np
import torch

from surfgrasp.geometry.transforms import transform_points
from surfgrasp.training.sampling import LocalSurfaceData

TORUS_R, TUBE_R = 0.35, 0.1
BUMP_C, BUMP_R = np.array([0.12, 0.06, 0.08]), 0.09


def handle_sdf(x: np.ndarray) -> np.ndarray:
    """SDF (N,) of the canonical shape at points x (N, 3)."""
    p = x - np.array([0.0, 0.0, -TORUS_R])
    q = np.stack((np.hypot(p[:, 0], p[:, 2]) - TORUS_R, p[:, 1]), -1)
    torus = np.linalg.norm(q, axis=-1) - TUBE_R
    bump = np.linalg.norm(x - BUMP_C, axis=-1) - BUMP_R
    return np.minimum(torus, bump)


def _grad(x: np.ndarray, eps: float = 1e-5) -> np.ndarray:
    g = np.stack([(handle_sdf(x + e) - handle_sdf(x - e)) / (2 * eps) for e in np.eye(3) * eps], -1)
    return g / np.linalg.norm(g, axis=-1, keepdims=True).clip(1e-12)


def surface_points(n: int, rng: np.random.Generator, extent: float = 0.8) -> np.ndarray:
    """About n points (n, 3) on the canonical surface within a cube of half-size ``extent``."""
    out = []
    while sum(len(o) for o in out) < n:
        x = rng.uniform(-extent, extent, size=(4 * n, 3))
        x = x[np.abs(handle_sdf(x)) < 0.15]
        for _ in range(4):  # Newton-like projection onto the zero level set
            x = x - handle_sdf(x)[:, None] * _grad(x)
        x = x[(np.abs(handle_sdf(x)) < 1e-5) & (np.abs(x).max(-1) < extent)]
        out.append(x)
    return np.concatenate(out)[:n]


def sample_canonical(
    n: int, rng: np.random.Generator, noise: tuple[float, float] = (0.02, 0.08), extent: float = 0.8
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n samples: half on the surface, 40 % perturbed near it, 10 % uniform.

    Returns points (n, 3), sdf (n,), on_surface (n,) bool.
    """
    ns = n // 2
    nn = int(0.4 * n)
    surf = surface_points(ns + nn, rng, extent)
    near = surf[ns:] + rng.normal(size=(nn, 3)) * rng.choice(noise, size=(nn, 1))
    uni = rng.uniform(-extent, extent, size=(n - ns - nn, 3))
    pts = np.concatenate((surf[:ns], near, uni))
    sdf = np.concatenate((np.zeros(ns), handle_sdf(near), handle_sdf(uni)))
    return pts, sdf, np.arange(n) < ns


def sample_shapes(T_D_canon: np.ndarray, n: int, seed: int = 0) -> LocalSurfaceData:
    """SDF samples (S shapes x n) of the canonical shape moved by T_D_canon (S, 4, 4)."""
    rng = np.random.default_rng(seed)
    P, D, O = [], [], []
    for T in T_D_canon:
        p, d, o = sample_canonical(n, rng)
        P.append(transform_points(T, p))
        D.append(d)
        O.append(o)
    return LocalSurfaceData(
        torch.tensor(np.stack(P), dtype=torch.float32),
        torch.tensor(np.stack(D), dtype=torch.float32),
        torch.tensor(np.stack(O)),
    )


def random_rigid(n: int, angle: float, trans: float, rng: np.random.Generator) -> np.ndarray:
    """n transforms (n, 4, 4): random axis and direction, rotation by ``angle`` [rad] and
    translation of length ``trans``; the first one is the identity."""
    from scipy.spatial.transform import Rotation

    Ts = np.tile(np.eye(4), (n, 1, 1))
    for i in range(1, n):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        Ts[i, :3, :3] = Rotation.from_rotvec(axis * angle).as_matrix()
        d = rng.normal(size=3)
        Ts[i, :3, 3] = d / np.linalg.norm(d) * trans
    return Ts
