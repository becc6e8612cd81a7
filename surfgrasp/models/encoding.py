"""Positional encoding with the coarse-to-fine (BARF) frequency window.

Layout of ``Gamma(X)`` for X (..., 3) and L bands:
``[X, sin(2^0 pi X), cos(2^0 pi X), sin(2^1 pi X), cos(2^1 pi X), ...]`` -> (..., 3 + 6 L);
L = 5 gives 33 dims (the release's SDF-Net input width).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from surfgrasp.models.config import EncodingConfig


def encoded_dim(in_dim: int, n_freqs: int) -> int:
    """Width of Gamma(X) for an ``in_dim``-d input."""
    return in_dim * (1 + 2 * n_freqs)


def band_weights(progress: float | None, n_freqs: int, start: float, end: float) -> Tensor:
    """BARF band weights (L,) in [0, 1] for training progress p in [0, 1].

    ``alpha = (p - start) / (end - start) * L``; band k gets
    ``(1 - cos(pi * clamp(alpha - k, 0, 1))) / 2``. ``progress=None`` -> all ones.
    """
    if progress is None:
        return torch.ones(n_freqs)
    if end <= start:  # degenerate window: a hard switch at ``start``
        return torch.full((n_freqs,), 1.0 if progress >= start else 0.0)
    alpha = (progress - start) / (end - start) * n_freqs
    k = torch.arange(n_freqs, dtype=torch.float64)
    x = (alpha - k).clamp(0.0, 1.0)
    return ((1.0 - torch.cos(math.pi * x)) / 2.0).float()


def positional_encoding(x: Tensor, cfg: EncodingConfig, progress: float | None = None) -> Tensor:
    """Gamma(X): (..., D) -> (..., D (1 + 2 L)); the raw X is never masked."""
    L = cfg.n_freqs
    if L == 0:
        return x
    freqs = (2.0 ** torch.arange(L, dtype=x.dtype, device=x.device)) * math.pi
    arg = x[..., None, :] * freqs[:, None]  # (..., L, D)
    if progress is None:  # all bands on (inference): no weights to multiply by
        bands = torch.cat((torch.sin(arg), torch.cos(arg)), -1)  # (..., L, 2D)
    else:
        w = band_weights(progress, L, cfg.window_start, cfg.window_end).to(x)[:, None]
        bands = torch.cat((torch.sin(arg) * w, torch.cos(arg) * w), -1)
    return torch.cat((x, bands.flatten(-2)), -1)
