"""Per-shape SDF samples and the sphere-restricted, category-balanced batch draw."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from surfgrasp.geometry.se3 import transform_points


@dataclass
class LocalSurfaceData:
    """SDF samples of S shapes, N each, in the demonstration frame D, in MODEL UNITS.

    points: (S, N, 3); sdf: (S, N) signed distance (positive outside);
    on_surface: (S, N) bool, True for surface points (sdf 0);
    valid: optional (S, N) bool, False for padding (shapes with fewer samples).
    """

    points: Tensor
    sdf: Tensor
    on_surface: Tensor
    valid: Tensor | None = None

    def __post_init__(self) -> None:
        self.points = torch.as_tensor(self.points, dtype=torch.float32)
        self.sdf = torch.as_tensor(self.sdf, dtype=torch.float32)
        self.on_surface = torch.as_tensor(self.on_surface, dtype=torch.bool)
        S, N = self.sdf.shape
        if self.points.shape != (S, N, 3) or self.on_surface.shape != (S, N):
            raise ValueError("points (S, N, 3), sdf (S, N), on_surface (S, N) must agree")
        if self.valid is None:
            self.valid = torch.ones(S, N, dtype=torch.bool)
        self.valid = torch.as_tensor(self.valid, dtype=torch.bool)

    @property
    def n_shapes(self) -> int:
        return self.sdf.shape[0]

    def scaled(self, factor: float) -> LocalSurfaceData:
        """Same samples with lengths multiplied by ``factor`` (e.g. metres -> model units)."""
        return LocalSurfaceData(self.points * factor, self.sdf * factor, self.on_surface, self.valid)

    def to(self, device: str | torch.device) -> LocalSurfaceData:
        return LocalSurfaceData(
            self.points.to(device), self.sdf.to(device), self.on_surface.to(device), self.valid.to(device)
        )


def stack_padded(parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> LocalSurfaceData:
    """Per-shape (points (n, 3), sdf (n,), on_surface (n,)) padded to the longest;
    ``valid`` marks real samples."""
    n = max(len(p[1]) for p in parts)
    S = len(parts)
    points = np.zeros((S, n, 3), np.float32)
    sdf = np.zeros((S, n), np.float32)
    on_surface = np.zeros((S, n), bool)
    valid = np.zeros((S, n), bool)
    for i, (p, d, o) in enumerate(parts):
        points[i, : len(d)], sdf[i, : len(d)], on_surface[i, : len(d)], valid[i, : len(d)] = p, d, o, True
    return LocalSurfaceData(points, sdf, on_surface, valid)


def inside_sphere(points: Tensor, H: Tensor, radius: float) -> Tensor:
    """(S, N) bool: sample X_D lies in the sphere ``|H X_D| <= radius`` around A's origin."""
    return transform_points(H, points).norm(dim=-1) <= radius


def category_masks(data: LocalSurfaceData) -> tuple[Tensor, Tensor, Tensor]:
    """(surface, positive, negative) masks (S, N) of valid samples."""
    surf = data.on_surface & data.valid
    off = ~data.on_surface & data.valid
    return surf, off & (data.sdf > 0), off & (data.sdf <= 0)


def split_counts(n: int, frac_surface: float, frac_positive: float) -> tuple[int, int, int]:
    """Samples per category (surface, positive, negative) summing to n."""
    ns, npos = round(n * frac_surface), round(n * frac_positive)
    if ns + npos > n:
        raise ValueError("frac_surface + frac_positive must be <= 1")
    return ns, npos, n - ns - npos


def draw_indices(
    inside: Tensor,
    masks: tuple[Tensor, ...],
    counts: tuple[int, ...],
    idx: Tensor,
    valid: Tensor,
    generator: torch.Generator,
) -> Tensor:
    """Sample indices (B, n) for shapes ``idx``: ``counts[k]`` draws from ``masks[k] & inside``.

    Draws are with replacement. A shape with no sample of a category inside the sphere
    falls back to any inside sample, then to any valid one, so the batch keeps its shape.
    All inputs are on the CPU (the generator is a CPU generator).
    """
    ins, val = inside[idx], valid[idx]
    fallback = torch.where(ins.any(1, keepdim=True), ins, val).float()
    out = []
    for mask, n in zip(masks, counts):
        if n == 0:
            continue
        w = (mask[idx] & ins).float()
        w = torch.where(w.sum(1, keepdim=True) > 0, w, fallback)
        out.append(torch.multinomial(w, n, replacement=True, generator=generator))
    return torch.cat(out, 1)
