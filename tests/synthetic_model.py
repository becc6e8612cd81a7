"""The small local-surface model several tests train on the analytic handle
(surfgrasp/training/synthetic.py) seen under known rigid perturbations."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from surfgrasp.models.config import HyperConfig, ModelConfig
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.config import TrainConfig
from surfgrasp.training.local_trainer import TrainResult, train_local_surface
from surfgrasp.training.synthetic import random_rigid, sample_shapes

QUICK = TrainConfig(
    total_steps=600,
    batch_shapes=4,
    samples_per_shape=400,
    lr_net=1e-3,
    lr_codes=1e-3,
    lr_pose=4e-3,
    fix_scale=True,
    reselect_every=4,
    progress_bar=False,
)


def small_model() -> LocalSurfaceModel:
    return LocalSurfaceModel(
        ModelConfig(code_dim=8, hidden=64, hyper=HyperConfig(mode="film", hidden=64)),
        torch.Generator().manual_seed(0),
    )


def train_synthetic(
    angle_rad: float, trans: float, rng_seed: int = 0, **overrides
) -> tuple[LocalSurfaceModel, TrainResult, np.ndarray]:
    """(model, training result, perturbations T (4, 4, 4)): 4 shapes, the first unperturbed,
    3000 samples each; ``overrides`` replace fields of :data:`QUICK`."""
    Ts = random_rigid(4, angle_rad, trans, np.random.default_rng(rng_seed))
    model = small_model()
    res = train_local_surface(
        model, sample_shapes(Ts, 3000, seed=1), replace(QUICK, **overrides), torch.Generator().manual_seed(0)
    )
    return model, res, Ts
