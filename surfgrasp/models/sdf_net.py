"""Functional SDF-Net: an MLP evaluated with per-shape parameters by batched matmul.

The net has ``n_layers`` linear layers; with the default 5 and width 256 this is
``in -> 256, 256 -> 256, 256 -> 256, 256 -> 256, 256 -> 1`` (docs/method.md#the-model: "5 linear
layers (3 hidden layers of 256)": the three 256 -> 256 layers), ReLU between layers and
a linear output. The parameters of each layer come from the Hyper-Net as a
:class:`LayerParams`; any field may be shared across shapes or per shape.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import torch
from torch import Tensor


@dataclass
class LayerParams:
    """Parameters of one linear layer ``y = x W (+ (x U) V) + b``, then FiLM.

    weight: (in, out) shared or (B, in, out) per shape.
    bias: (out,) shared or (B, out) per shape.
    u, v: optional low-rank update factors (B, in, k) and (B, k, out).
    scale, shift: optional FiLM modulation (B, out): ``y <- y (1 + scale) + shift``.
    """

    weight: Tensor
    bias: Tensor
    u: Tensor | None = None
    v: Tensor | None = None
    scale: Tensor | None = None
    shift: Tensor | None = None

    def __post_init__(self) -> None:
        if (self.u is None) != (self.v is None) or (self.scale is None) != (self.shift is None):
            raise ValueError("LayerParams: u and v, and scale and shift, come in pairs")


SDFParams = list[LayerParams]


def layer_dims(in_dim: int, hidden: int, n_layers: int) -> list[tuple[int, int]]:
    """(in, out) of each linear layer: in -> hidden, (n_layers - 2) x hidden -> hidden, hidden -> 1."""
    if n_layers < 2:
        raise ValueError("the SDF-Net needs at least 2 linear layers")
    widths = [in_dim] + [hidden] * (n_layers - 1) + [1]
    return list(itertools.pairwise(widths))


def apply_layer(x: Tensor, p: LayerParams) -> Tensor:
    """One linear layer on x (B, P, in) -> (B, P, out)."""
    if p.scale is not None and p.shift is not None and _fold_gain(p):
        # x (W diag(1 + s)) + (b (1 + s) + t): the same layer with the FiLM gain folded into
        # per-shape weights. When W is trained, its gradient is a product over all the
        # samples either way, and this form saves three passes over (B, P, out) per step
        # (the gain's gradient comes from the small (B, in, out) weight gradient instead).
        gain = 1.0 + p.scale
        shift = torch.addcmul(p.shift, p.bias, gain)
        return torch.baddbmm(shift[:, None], x, p.weight * gain[:, None])
    y = torch.bmm(x, p.weight) if p.weight.dim() == 3 else x @ p.weight
    if p.u is not None and p.v is not None:
        y = y + torch.bmm(torch.bmm(x, p.u), p.v)
    bias = p.bias[:, None] if p.bias.dim() == 2 else p.bias
    if p.scale is not None and p.shift is not None:
        # (y + b)(1 + s) + t with the bias folded into the shift: one pass over (B, P, out)
        gain = 1.0 + p.scale[:, None]
        return torch.addcmul(torch.addcmul(p.shift[:, None], bias, gain), y, gain)
    return y + bias


def _fold_gain(p: LayerParams) -> bool:
    """Fold the FiLM gain into the weight while training the shared weight (the layer's
    gradient with respect to W is then needed anyway). Not when fitting codes to a frozen
    net: with many candidates the per-row weights would cost more than they save."""
    return p.weight.dim() == 2 and p.bias.dim() == 1 and p.weight.requires_grad and torch.is_grad_enabled()


def sdf_forward(params: SDFParams, x: Tensor) -> Tensor:
    """Evaluate the SDF-Net on encoded points x (B, P, in) -> sdf (B, P)."""
    h = x
    for i, p in enumerate(params):
        h = apply_layer(h, p)
        if i < len(params) - 1:
            h = torch.relu_(h)  # in place: no layer's backward needs its pre-activation output
    return h[..., 0]
