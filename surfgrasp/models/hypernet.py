"""Hyper-Net: shape code (B, code_dim) -> per-shape SDF-Net parameters.

Modes (``HyperConfig.mode``):

- ``"full"``: every weight and bias of the SDF-Net is predicted, one small MLP per
  parameter tensor (as the authors' release). Width 256 -> about 53 M parameters.
- ``"film"``: shared base SDF-Net weights; per layer the code predicts a FiLM
  scale and shift of the layer output, ``y (1 + scale) + shift``.
- ``"lowrank"``: shared base weights plus a per-shape rank-k update
  ``W + U V`` and a bias offset per layer.

Every predicting MLP ends in a layer initialised Kaiming / 100 (release), so at init the
predicted parameters are almost independent of the code: in "full" mode the last layer's
bias holds a standard PyTorch initialisation of the target tensor, in the other modes the
modulation starts at (almost) zero around the standard-initialised base net.
"""

from __future__ import annotations

import math
from typing import cast

import torch
from torch import Tensor, nn

from surfgrasp.models.config import HYPER_MODES, HyperConfig
from surfgrasp.models.sdf_net import LayerParams, SDFParams

# Release: the last hyper layer is Kaiming-initialised and divided by 100 so that the
# code's influence starts tiny and the initial SDF-Net is near a standard init.
_LAST_LAYER_SCALE = 1e-2


def _mlp(
    code_dim: int, hidden: int, hidden_layers: int, out_dim: int, gen: torch.Generator | None
) -> nn.Sequential:
    layers: list[nn.Module] = []
    d = code_dim
    for _ in range(hidden_layers):
        lin = nn.Linear(d, hidden)
        _default_init(lin.weight.T, lin.bias, gen)
        layers += [lin, nn.ReLU()]
        d = hidden
    last = nn.Linear(d, out_dim)
    with torch.no_grad():
        nn.init.kaiming_normal_(last.weight, nonlinearity="relu", generator=gen)
        last.weight.mul_(_LAST_LAYER_SCALE)
        last.bias.zero_()
    layers.append(last)
    return nn.Sequential(*layers)


def _last(net: nn.Module) -> nn.Linear:
    """The output layer of a predicting MLP built by :func:`_mlp` (typed for the checker)."""
    return cast(nn.Linear, cast(nn.Sequential, net)[-1])


def _default_init(weight_in_out: Tensor, bias: Tensor, gen: torch.Generator | None) -> None:
    """nn.Linear's default init, U(-1/sqrt(fan_in), 1/sqrt(fan_in)), on an (in, out) weight."""
    bound = 1.0 / math.sqrt(weight_in_out.shape[0])
    with torch.no_grad():
        nn.init.uniform_(weight_in_out, -bound, bound, generator=gen)
        nn.init.uniform_(bias, -bound, bound, generator=gen)


class HyperNet(nn.Module):
    """Maps codes (B, code_dim) to SDF-Net parameters for layers ``dims`` [(in, out), ...]."""

    def __init__(
        self,
        code_dim: int,
        dims: list[tuple[int, int]],
        cfg: HyperConfig,
        generator: torch.Generator | None = None,
    ):
        super().__init__()
        if cfg.mode not in HYPER_MODES:
            raise ValueError(f"hyper mode {cfg.mode!r} not in {HYPER_MODES}")
        self.mode, self.dims, self.rank = cfg.mode, list(dims), cfg.rank
        g = generator
        mk = lambda n: _mlp(code_dim, cfg.hidden, cfg.hidden_layers, n, g)  # noqa: E731
        if self.mode == "full":
            self.weight_nets = nn.ModuleList(mk(i * o) for i, o in dims)
            self.bias_nets = nn.ModuleList(mk(o) for _, o in dims)
            for (i, o), wn, bn in zip(dims, self.weight_nets, self.bias_nets):
                w, b = _last(wn).bias.view(i, o), _last(bn).bias
                _default_init(w, b, g)
            return
        self.base_w = nn.ParameterList(nn.Parameter(torch.empty(i, o)) for i, o in dims)
        self.base_b = nn.ParameterList(nn.Parameter(torch.empty(o)) for _, o in dims)
        for w, b in zip(self.base_w, self.base_b):
            _default_init(w, b, g)
        k = self.rank
        outs = [2 * o for _, o in dims] if self.mode == "film" else [i * k + k * o + o for i, o in dims]
        self.mod_nets = nn.ModuleList(mk(n) for n in outs)
        if self.mode == "lowrank":
            # V's part of the last bias is random so that dL/dU is non-zero at U = 0.
            for (i, o), net in zip(dims, self.mod_nets):
                with torch.no_grad():
                    _last(net).bias[i * k : i * k + k * o].normal_(0.0, 1.0 / math.sqrt(k), generator=g)

    def forward(self, z: Tensor) -> SDFParams:
        """Codes (B, code_dim) -> list of per-layer :class:`LayerParams` for B shapes."""
        B = z.shape[0]
        if self.mode == "full":
            return [
                LayerParams(weight=wn(z).view(B, i, o), bias=bn(z))
                for (i, o), wn, bn in zip(self.dims, self.weight_nets, self.bias_nets)
            ]
        out = []
        for (i, o), w, b, net in zip(self.dims, self.base_w, self.base_b, self.mod_nets):
            m = net(z)
            if self.mode == "film":
                scale, shift = m.split(o, 1)
                out.append(LayerParams(weight=w, bias=b, scale=scale, shift=shift))
                continue
            k = self.rank
            u = m[:, : i * k].view(B, i, k)
            v = m[:, i * k : i * k + k * o].view(B, k, o)
            out.append(LayerParams(weight=w, bias=b + m[:, i * k + k * o :], u=u, v=v))
        return out
