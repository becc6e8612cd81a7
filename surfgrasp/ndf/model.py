"""The NDF occupancy network and its descriptor field (docs/ndf.md).

Encoder: ``VNPointNet`` on the cloud centred on its mean and scaled to model units, a
latent z of C vectors (rotates with the cloud), normalised to unit RMS length.
Decoder: an MLP on rotation-invariant features of a query point q (in the same
centred, scaled frame) with z, as in VN-OccNet:
the C inner products <z_c, q>, |q|^2 and the C x 3 products z Z'^T with Z' = VNLinear(z)
(3 vectors); every one is unchanged when q and z rotate together. The occupancy logit is
the last layer; the descriptor of q is the concatenation of the hidden layers' activations.

The first layer is evaluated factored, not on the concatenated features: its weights on
the C inner products fold into one 3 x H map per cloud, q . (sum_c W_c z_c), and the
z Z'^T part is one H-vector per cloud, so a query costs a 3 x H product instead of a
(4C + 1) x H one (the same function; docs/ndf.md).

Encode once, query many: :meth:`NdfNet.encode` then :meth:`NdfNet.decode` (or
:func:`encode_cloud` / :func:`cloud_descriptors` in metres).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load_file
from torch import Tensor, nn

from surfgrasp.artifacts import MODEL_CONFIG_FILE as CONFIG_FILE
from surfgrasp.artifacts import MODEL_FILE, NDF_TRAIN_INFO_FILE
from surfgrasp.models.io import atomic_save_json, atomic_save_tensors
from surfgrasp.ndf.clouds import fps_subsamples
from surfgrasp.ndf.config import CloudSampling, NdfModelConfig
from surfgrasp.ndf.vn import VNLinear, VNPointNet

INVARIANT_DIRECTIONS = 3  # vectors of Z' in the z Z'^T invariant


class NdfNet(nn.Module):
    def __init__(self, cfg: NdfModelConfig):
        super().__init__()
        self.cfg = cfg
        C, H = cfg.latent_channels, cfg.decoder_hidden
        self.encoder = VNPointNet(
            cfg.encoder_hidden, cfg.encoder_layers, C, cfg.negative_slope, cfg.encoder_knn
        )
        self.z_dirs = VNLinear(C, INVARIANT_DIRECTIONS)
        dims = [C + 1 + C * INVARIANT_DIRECTIONS] + [H] * cfg.decoder_layers
        self.hidden = nn.ModuleList(nn.Linear(a, b) for a, b in itertools.pairwise(dims))
        self.head = nn.Linear(H, 1)

    @property
    def descriptor_dim(self) -> int:
        return self.cfg.decoder_hidden * self.cfg.decoder_layers

    def encode(self, points: Tensor) -> Tensor:
        """Centred clouds (B, N, 3) in model units -> latents (B, C, 3), scaled to unit RMS
        vector length. Mean pooling of a centred cloud's features cancels most of them
        (a mug is nearly symmetric about its axis): untrained latents are ~1e-3 of the
        cloud's size, which would leave the decoder's inner products without gradient.
        The common scale factor is invariant, so equivariance is kept."""
        return unit_rms(self.encoder(points))

    def invariants(self, z: Tensor, q: Tensor) -> Tensor:
        """Rotation-invariant decoder input (B, Q, C + 1 + 3C) of queries q (B, Q, 3): the
        first layer's input as written; :meth:`activations` evaluates it factored."""
        dots = torch.einsum("bcd,bqd->bqc", z, q)
        norm = (q * q).sum(-1, keepdim=True)
        return torch.cat([dots, norm, self._zz(z)[:, None, :].expand(-1, q.shape[1], -1)], dim=-1)

    def _zz(self, z: Tensor) -> Tensor:
        return torch.einsum("bcd,bkd->bck", z, self.z_dirs(z)).flatten(1)

    def activations(self, z: Tensor, q: Tensor) -> list[Tensor]:
        """The hidden layers' activations [(B, Q, H)] * L of queries q (B, Q, 3).

        The first layer equals ``self.hidden[0](self.invariants(z, q))``, factored per cloud:
        sum_c W_hc <z_c, q> = q . M_h with M = sum_c W_c z_c (B, 3, H), and the z Z'^T
        columns give one bias per cloud."""
        first = self.hidden[0]
        C = z.shape[1]
        W = first.weight  # (H, C + 1 + 3C)
        M = torch.einsum("hc,bcd->bdh", W[:, :C], z)
        bias = torch.addmm(first.bias, self._zz(z), W[:, C + 1 :].T)  # (B, H)
        h = torch.relu(torch.baddbmm(bias[:, None, :], q, M) + (q * q).sum(-1, keepdim=True) * W[:, C])
        acts = [h]
        for layer in self.hidden[1:]:
            h = torch.relu(layer(h))
            acts.append(h)
        return acts

    def decode(self, z: Tensor, q: Tensor) -> tuple[Tensor, Tensor]:
        """(occupancy logits (B, Q), descriptors (B, Q, L * H)) of queries q (B, Q, 3)."""
        acts = self.activations(z, q)
        return self.head(acts[-1])[..., 0], torch.cat(acts, dim=-1)

    def descriptor_l1(self, z: Tensor, q: Tensor, target: Tensor) -> Tensor:
        """Mean absolute difference (B,) between the descriptors of q (B, Q, 3) and
        ``target`` (Q, L * H) or (B, Q, L * H), layer by layer: the same number as
        ``(decode(z, q)[1] - target).abs().mean((1, 2))`` without building the
        concatenation, whose copies and backward took a quarter to a third of a pose step."""
        acts = self.activations(z, q)
        H = acts[0].shape[-1]
        total = sum((h - target[..., i * H : (i + 1) * H]).abs().sum(dim=(1, 2)) for i, h in enumerate(acts))
        return total / (q.shape[1] * H * len(acts))

    def forward(self, points: Tensor, q: Tensor) -> Tensor:
        return self.decode(self.encode(points), q)[0]


@dataclass
class Latent:
    """An encoded cloud: latent (1, C, 3), its centre [m] and the metres-to-units factor."""

    z: Tensor
    centre_m: np.ndarray
    units_per_m: float

    def to_units(self, points_m: np.ndarray) -> Tensor:
        return torch.as_tensor((points_m - self.centre_m) * self.units_per_m, dtype=torch.float32)


def unit_rms(z: Tensor) -> Tensor:
    """Latents (B, C, 3) scaled to unit RMS vector length (a rotation-invariant factor)."""
    return z / (z.square().sum(-1).mean(-1)[:, None, None] + 1e-12).sqrt()


def encode_cloud(
    net: NdfNet,
    cloud_m: np.ndarray,
    points: int = 0,
    repeats: int = 1,
    rng: np.random.Generator | None = None,
) -> Latent:
    """Encode a cloud (N, 3) in metres once; queries then go through :func:`cloud_descriptors`.

    ``points > 0``: the latent is the mean of ``repeats`` latents, each of a subsample of
    ``points`` points drawn as the model's ``cfg.cloud_sampling`` says (the way it was
    trained): random points without replacement, or
    a farthest-point subsample from a random start; all of them when the cloud is smaller.
    The encoder's first layer reads each point's nearest-neighbour edges, whose length
    scales with the point spacing, so a model sees the density it was trained on
    (``ndf.train.cloud_points``); averaging removes most of one subsample's noise. Every
    subsample is centred on one centre: the whole cloud's mean (random), the subsamples'
    mean (fps: an even spread's mean, as in training, where a scan's denser near side would
    pull the whole cloud's). A mean of equivariant latents in one frame is equivariant.
    """
    cloud_m = np.asarray(cloud_m, np.float64)
    rng = rng if rng is not None else np.random.default_rng(0)
    fps = CloudSampling(net.cfg.cloud_sampling) == CloudSampling.fps
    if points > 0 and len(cloud_m) > points:
        if fps:
            batch = fps_subsamples(cloud_m, points, repeats, rng)  # (R, points, 3)
        else:
            idx = np.stack([rng.choice(len(cloud_m), size=points, replace=False) for _ in range(repeats)])
            batch = cloud_m[idx]
    else:
        batch = cloud_m[None]
    centre = batch.reshape(-1, 3).mean(0) if fps else cloud_m.mean(0)
    pts = torch.as_tensor((batch - centre) * net.cfg.units_per_m, dtype=torch.float32)
    with torch.no_grad():
        z = unit_rms(net.encode(pts).mean(0, keepdim=True))
    return Latent(z, centre, net.cfg.units_per_m)


def cloud_descriptors(net: NdfNet, latent: Latent, queries_units: Tensor) -> Tensor:
    """Descriptors (S, Q, D) of query batches (S, Q, 3) given in the latent's units frame."""
    z = latent.z.expand(queries_units.shape[0], -1, -1)
    return net.decode(z, queries_units)[1]


def descriptor_l1(net: NdfNet, latent: Latent, queries_units: Tensor, target: Tensor) -> Tensor:
    """Mean absolute descriptor difference (S,) of query batches (S, Q, 3) from ``target``
    (Q, D): :meth:`NdfNet.descriptor_l1` on the latent."""
    return net.descriptor_l1(latent.z.expand(queries_units.shape[0], -1, -1), queries_units, target)


def save_ndf(directory: Path, net: NdfNet, info: dict) -> None:
    """``model.safetensors``, ``config.json`` (the model config) and ``train.json`` (``info``)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    atomic_save_tensors(net.state_dict(), directory / MODEL_FILE)
    atomic_save_json(dataclasses.asdict(net.cfg), directory / CONFIG_FILE)
    atomic_save_json(info, directory / NDF_TRAIN_INFO_FILE)


class NdfMissingError(FileNotFoundError):
    """No trained NDF model in the directory."""


def load_ndf(directory: Path, device: str = "cpu") -> NdfNet:
    directory = Path(directory)
    for name in (MODEL_FILE, CONFIG_FILE):
        if not (directory / name).is_file():
            raise NdfMissingError(
                f"{directory}: no trained NDF model ({name} missing); "
                "train it with `python stages/train_ndf.py`"
            )
    net = NdfNet(NdfModelConfig(**json.loads((directory / CONFIG_FILE).read_text())))
    net.load_state_dict(load_file(str(directory / MODEL_FILE)))
    return net.to(device).eval()


def random_rotations(n: int, generator: torch.Generator) -> Tensor:
    """n rotations (n, 3, 3) uniform on SO(3) (normalised Gaussian quaternions)."""
    q = torch.randn(n, 4, generator=generator)
    q = q / q.norm(dim=1, keepdim=True)
    w, x, y, z = q.unbind(1)
    return torch.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - z * w),
            2 * (x * z + y * w),
            2 * (x * y + z * w),
            1 - 2 * (x * x + z * z),
            2 * (y * z - x * w),
            2 * (x * z - y * w),
            2 * (y * z + x * w),
            1 - 2 * (x * x + y * y),
        ],
        dim=1,
    ).reshape(n, 3, 3)
