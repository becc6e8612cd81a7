"""Vector Neuron layers (Deng et al., ICCV 2021): features are lists of 3-vectors.

A feature tensor has shape (..., C, 3): C channels, each a vector in R^3. Every layer
commutes with a rotation R acting on the last axis (``f(x R^T) = f(x) R^T``):
- ``VNLinear`` mixes channels only (W acts on C, never on the 3 coordinates);
- ``VNLeakyReLU`` keeps a vector q where it lies on the positive side of a learned
  direction k = U x and otherwise removes its component along k (both q and k rotate
  with the input, so the test <q, k> >= 0 is invariant);
- ``vn_mean_pool`` averages over points (a linear map, so equivariant).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

EPS = 1e-6


class VNLinear(nn.Module):
    """x (..., C_in, 3) -> W x (..., C_out, 3); no bias (a bias vector would not rotate)."""

    def __init__(self, c_in: int, c_out: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(c_out, c_in))
        # Unit gain: a channel mix keeps the features' scale through the stack.
        nn.init.normal_(self.weight, std=c_in**-0.5)

    def forward(self, x: Tensor) -> Tensor:
        return torch.einsum("oc,...cd->...od", self.weight, x)


class VNLeakyReLU(nn.Module):
    """VN-ReLU with a learned direction per channel; ``negative_slope`` keeps that share of
    the input where the plain VN-ReLU would project (0: the VN-ReLU itself)."""

    def __init__(self, channels: int, negative_slope: float = 0.2):
        super().__init__()
        self.direction = VNLinear(channels, channels)
        self.negative_slope = negative_slope

    def forward(self, q: Tensor) -> Tensor:
        k = self.direction(q)
        dot = (q * k).sum(-1, keepdim=True)
        k_sq = (k * k).sum(-1, keepdim=True)
        projected = q - (dot / (k_sq + EPS)) * k
        relu = torch.where(dot >= 0, q, projected)
        return self.negative_slope * q + (1.0 - self.negative_slope) * relu


class VNBlock(nn.Module):
    """VN linear layer followed by VN-LeakyReLU."""

    def __init__(self, c_in: int, c_out: int, negative_slope: float):
        super().__init__()
        self.linear = VNLinear(c_in, c_out)
        self.act = VNLeakyReLU(c_out, negative_slope)

    def forward(self, x: Tensor) -> Tensor:
        return self.act(self.linear(x))


def vn_mean_pool(x: Tensor, dim: int = -3) -> Tensor:
    """Mean over the points axis of (..., N, C, 3) features."""
    return x.mean(dim=dim)


def edge_features(points: Tensor, k: int) -> Tensor:
    """(B, N, 3, 3): per point i the mean over its k nearest neighbours j of the edge
    vectors p_j - p_i, p_i and p_i x p_j, i.e. (m_i - p_i, p_i, p_i x m_i) with m_i the
    neighbours' mean. All rotate with the cloud (the neighbours do not change); averaging
    before the first layer keeps the cost per point, not per edge."""
    k = min(k, points.shape[1])
    idx = torch.cdist(points, points).topk(k, dim=-1, largest=False).indices  # (B, N, k)
    flat = idx.flatten(1)[..., None].expand(-1, -1, 3)
    m = torch.gather(points, 1, flat).view(*idx.shape, 3).mean(dim=2)
    return torch.stack([m - points, points, torch.cross(points, m, dim=-1)], dim=-2)


class VNPointNet(nn.Module):
    """Equivariant PointNet: centred points (B, N, 3) -> latent (B, C, 3).

    The input layer is a VN block on each point's k-nearest-neighbour edge vectors
    (VN-PointNet's edge convolution, averaged over the neighbours first; a single vector p per
    point would leave every feature parallel to p and the pooled latent zero for a
    centred cloud). Per-point VN blocks follow; after each block the point features are
    concatenated with their mean over the cloud (PointNet's global feature); a final VN
    linear layer and mean pooling give C latent vectors.
    """

    def __init__(self, hidden: int, layers: int, latent: int, negative_slope: float, knn: int = 16):
        super().__init__()
        self.knn = knn
        self.input = VNBlock(3, hidden, negative_slope)
        self.blocks = nn.ModuleList(VNBlock(2 * hidden, hidden, negative_slope) for _ in range(layers))
        self.out = VNLinear(2 * hidden, latent)

    def forward(self, points: Tensor) -> Tensor:
        x = self.input(edge_features(points, self.knn))  # (B, N, H, 3)
        for block in self.blocks:
            x = block(self._with_global(x))
        return vn_mean_pool(self.out(self._with_global(x)))

    @staticmethod
    def _with_global(x: Tensor) -> Tensor:
        g = vn_mean_pool(x, dim=-3)[..., None, :, :].expand_as(x)
        return torch.cat([x, g], dim=-2)
