"""Self-aligning implicit local-surface model: Hyper-Net + SDF-Net + encoding, and the
per-shape latent codes (shape code, pose/scale refinement code).

Frames (docs/conventions.md): training samples live in the demonstration frame ``D``,
the network in the model's aligned frame ``A``. The refinement matrix
``H = se3_exp(beta) @ diag(C, 1)`` maps D-points into A (docs/method.md#the-alignment: ``X' = H [X 1]^T``),
so ``H = T_A_D`` and the paper's ``i T_DA = inv(H_i)``. At inference the same holds with
the candidate frame in place of D: ``H = T_A_C``. All lengths are in model units.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from surfgrasp.geometry.se3 import se3_exp
from surfgrasp.models.config import ModelConfig
from surfgrasp.models.encoding import encoded_dim, positional_encoding
from surfgrasp.models.hypernet import HyperNet
from surfgrasp.models.sdf_net import SDFParams, layer_dims, sdf_forward

__all__ = [
    "LatentCodes",
    "LocalSurfaceModel",
    "RefinementCodes",
    "new_model",
    "refinement_matrix",
    "sdf_unit_factor",
]


class LocalSurfaceModel(nn.Module):
    """Encode-once / query-many SDF model of one surface type, in the aligned frame A."""

    def __init__(self, cfg: ModelConfig, generator: torch.Generator | None = None):
        super().__init__()
        self.cfg = cfg
        dims = layer_dims(encoded_dim(3, cfg.encoding.n_freqs), cfg.hidden, cfg.n_layers)
        self.hyper = HyperNet(cfg.code_dim, dims, cfg.hyper, generator)

    def decode_code(self, z: Tensor) -> SDFParams:
        """Shape codes (B, code_dim) -> per-shape SDF-Net parameters."""
        if z.dim() != 2 or z.shape[1] != self.cfg.code_dim:
            raise ValueError(f"codes must be (B, {self.cfg.code_dim}), got {tuple(z.shape)}")
        return self.hyper(z)

    def query(self, params: SDFParams, points: Tensor, progress: float | None = None) -> Tensor:
        """SDF (B, P) [model units] at points (B, P, 3) in frame A.

        ``progress`` in [0, 1] applies the coarse-to-fine band window (training);
        ``None`` uses the full encoding (inference).
        """
        if points.dim() != 3 or points.shape[-1] != 3:
            raise ValueError(f"points must be (B, P, 3), got {tuple(points.shape)}")
        return sdf_forward(params, positional_encoding(points, self.cfg.encoding, progress))

    def forward(self, z: Tensor, points: Tensor, progress: float | None = None) -> Tensor:
        """``query(decode_code(z), points, progress)``: (B, code), (B, P, 3) -> (B, P)."""
        return self.query(self.decode_code(z), points, progress)


def refinement_matrix(beta: Tensor, scale: Tensor) -> Tensor:
    """``H = se3_exp(beta) @ diag(C, 1)``: beta (N, 6) [omega, t], C (N, 3) -> (N, 4, 4).

    ``X_A = R (C * X) + V t``: scale first, then rotation, then translation.
    """
    T = se3_exp(beta)
    return torch.cat((T[:, :, :3] * scale[:, None, :], T[:, :, 3:]), -1)


def sdf_unit_factor(scale: Tensor) -> Tensor:
    """(B, 1): A-units per D-unit of an SDF under scale C (B, 3), the cube root of prod(C)."""
    return scale.abs().prod(-1, keepdim=True).clamp_min(1e-12) ** (1.0 / 3.0)


class RefinementCodes(nn.Module):
    """Per-shape pose (beta (n, 6), zeros) and scale (C (n, 3), ones) codes.

    ``fix_pose`` / ``fix_scale`` freeze beta / C (no gradient). ``anchor`` (index or None)
    pins that shape's H to the identity: the anchor defines the common frame A.
    ``init_scale`` (n,): each shape's isotropic C at the start (default ones), e.g. 1 / its
    size relative to the anchor's (stage train's ``place_by_size``).
    """

    free: Tensor  # (n,) buffer: 0 for the anchor, 1 for every other shape

    def __init__(
        self,
        n: int,
        fix_pose: bool = False,
        fix_scale: bool = False,
        anchor: int | None = None,
        init_scale: Tensor | None = None,
    ):
        super().__init__()
        self.beta = nn.Parameter(torch.zeros(n, 6), requires_grad=not fix_pose)
        scale = torch.ones(n, 3)
        if init_scale is not None:
            init = torch.as_tensor(init_scale, dtype=torch.float32).reshape(-1)
            if init.shape != (n,) or not bool(torch.isfinite(init).all() and (init > 0).all()):
                raise ValueError(f"init_scale must be {n} finite values > 0, got shape {tuple(init.shape)}")
            scale = scale * init[:, None]
        self.scale = nn.Parameter(scale, requires_grad=not fix_scale)
        free = torch.ones(n)
        if anchor is not None:
            free[anchor] = 0.0
        self.register_buffer("free", free)
        self.fix_pose, self.fix_scale, self.anchor = fix_pose, fix_scale, anchor

    def effective(self, idx: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """(beta (B, 6), C (B, 3)) with the anchor replaced by the identity."""
        beta: Tensor = self.beta
        scale: Tensor = self.scale
        free = self.free
        if idx is not None:
            beta, scale, free = beta[idx], scale[idx], free[idx]
        # Multiplying (not indexing) keeps the anchor's gradient exactly zero, so Adam
        # never moves it.
        f = free[:, None]
        return beta * f, scale * f + (1.0 - f)

    def H(self, idx: Tensor | None = None) -> Tensor:
        """Refinement matrices T_A_D (B, 4, 4) of shapes ``idx`` (all when None)."""
        return refinement_matrix(*self.effective(idx))


class LatentCodes(nn.Module):
    """All per-shape latents of an auto-decoder: shape codes (n, code_dim) + refinement."""

    def __init__(
        self,
        n: int,
        code_dim: int,
        code_std: float = 0.01,
        fix_pose: bool = False,
        fix_scale: bool = False,
        anchor: int | None = None,
        generator: torch.Generator | None = None,
        init_scale: Tensor | None = None,
    ):
        super().__init__()
        z = torch.randn(n, code_dim, generator=generator) * code_std  # release: N(0, 0.01^2)
        self.shape_codes = nn.Parameter(z)
        self.refine = RefinementCodes(n, fix_pose, fix_scale, anchor, init_scale)

    @property
    def n(self) -> int:
        return self.shape_codes.shape[0]


def new_model(model_cfg: ModelConfig, seed: int) -> tuple[LocalSurfaceModel, torch.Generator]:
    gen = torch.Generator().manual_seed(seed)
    return LocalSurfaceModel(model_cfg, generator=gen), gen
