"""Occupancy training data for NDF: surface clouds and labelled query points per shape.

Shapes come from the SDF samples of stage `sample` (data/sdf/<obj>.npz: occupied where
sdf < 0) or are generated here: extra procedural mugs, meshed by the mug generator and
labelled by the same DeepSDF-style sampler (exact signed distance by ray casting), with
seeds in their own namespace so they never coincide with a prepared object.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace

import numpy as np
import torch
from torch import Tensor

from surfgrasp.artifacts import SdfSamples
from surfgrasp.ndf.clouds import fps_subsamples
from surfgrasp.ndf.model import random_rotations
from surfgrasp.objects.params import FamilyParams
from surfgrasp.objects.registry import generate_object
from surfgrasp.sdf.sampler import SampleSpec, sample_sdf


def sample_spec(cfg) -> SampleSpec:
    """The sampler's spec from ``data.sdf`` (SdfConfig), field by field."""
    return SampleSpec(**{f: getattr(cfg, f) for f in SampleSpec.__dataclass_fields__})


@dataclass
class OccupancyShape:
    name: str
    surface: np.ndarray  # (M, 3) float32 metres, object frame
    points: np.ndarray  # (K, 3) float32 labelled query points
    sdf: np.ndarray  # (K,) float32 signed distance [m], negative inside


def from_samples(name: str, s: SdfSamples, cap: int, rng: np.random.Generator) -> OccupancyShape:
    keep = np.arange(len(s.sdf))
    if len(keep) > cap:
        keep = np.sort(rng.choice(keep, size=cap, replace=False))
    return OccupancyShape(
        name,
        s.surface_points.astype(np.float32),
        s.points[keep].astype(np.float32),
        s.sdf[keep].astype(np.float32),
    )


def generated_seed(seed: int, namespace: str, index: int) -> int:
    """Seed of the index-th generated shape of a namespace ("extra", "val")."""
    words = [seed, zlib.crc32(f"ndf/{namespace}".encode()), index]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def generated_shapes(
    family: str,
    namespace: str,
    count: int,
    seed: int,
    params: FamilyParams,
    spec: SampleSpec,
    samples_per_shape: int,
) -> list[OccupancyShape]:
    """``count`` procedural objects of ``family`` with SDF-sampler occupancy labels."""
    spec = replace(spec, num_samples=samples_per_shape)
    out = []
    for i in range(count):
        s = generated_seed(seed, namespace, i)
        obj = generate_object(family, s, params, name=f"ndf_{namespace}_{i:03d}")
        samples = sample_sdf(obj.mesh, spec, np.random.default_rng(s))
        out.append(from_samples(obj.name, samples, samples_per_shape, np.random.default_rng(s)))
    return out


class ShapeBank:
    """Shapes as tensors, and rotated training batches drawn from them."""

    def __init__(
        self,
        shapes: list[OccupancyShape],
        margin_m: float = 0.0,
        fps_points: int = 0,
        fps_pool: int = 16,
        seed: int = 0,
    ):
        """Occupied: sdf < ``margin_m`` (0: the solid itself; > 0: the solid dilated).

        ``fps_points > 0``: each shape's input clouds are ``fps_pool`` farthest-point
        subsamples of that many points (:func:`fps_subsamples`, seeded by ``seed`` and the
        shape's index), made once; :meth:`batch` then draws one of them per shape.
        """
        if not shapes:
            raise ValueError("NDF training needs at least one shape")
        self.names = [s.name for s in shapes]
        self.surface = [torch.as_tensor(s.surface) for s in shapes]
        self.points = [torch.as_tensor(s.points) for s in shapes]
        self.occupied = [torch.as_tensor(s.sdf < margin_m) for s in shapes]
        self.fps_points = fps_points
        self.pools = (
            [
                torch.as_tensor(
                    fps_subsamples(s.surface, fps_points, fps_pool, np.random.default_rng([seed, i])),
                    dtype=torch.float32,
                )
                for i, s in enumerate(shapes)
            ]
            if fps_points > 0
            else []
        )

    def occupied_fraction(self) -> float:
        return float(torch.cat(self.occupied).float().mean())

    def __len__(self) -> int:
        return len(self.names)

    def batch(
        self,
        idx: list[int],
        cloud_points: int,
        query_points: int,
        units_per_m: float,
        gen: torch.Generator,
        scale_jitter: float = 0.0,
    ) -> tuple[Tensor, Tensor, Tensor]:
        """(clouds (B, N, 3), queries (B, Q, 3), labels (B, Q)): each shape's cloud (random
        points, or one of its farthest-point subsamples) is centred on its mean, scaled to
        units and turned by its own random rotation, the queries by the same centre, scale
        and rotation."""
        if self.pools and cloud_points != self.fps_points:
            raise ValueError(f"the bank holds {self.fps_points}-point clouds, not {cloud_points}")
        clouds, queries, labels = [], [], []
        for i in idx:
            if self.pools:
                c = self.pools[i][int(torch.randint(len(self.pools[i]), (1,), generator=gen))]
            else:
                c = self.surface[i][torch.randint(len(self.surface[i]), (cloud_points,), generator=gen)]
            j = torch.randint(len(self.points[i]), (query_points,), generator=gen)
            centre = c.mean(0)
            clouds.append(c - centre)
            queries.append(self.points[i][j] - centre)
            labels.append(self.occupied[i][j])
        R = random_rotations(len(idx), gen)
        s = units_per_m * (1.0 + scale_jitter * (2.0 * torch.rand(len(idx), 1, 1, generator=gen) - 1.0))
        cloud = torch.stack(clouds) @ R.transpose(1, 2) * s
        query = torch.stack(queries) @ R.transpose(1, 2) * s
        return cloud, query, torch.stack(labels).float()
