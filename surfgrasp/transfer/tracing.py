"""Trace helpers of transfer: the model's surface on the candidates as they are fitted."""

from __future__ import annotations

import numpy as np
import torch

from surfgrasp.geometry.grasp import units_to_metres
from surfgrasp.geometry.transforms import transform_points
from surfgrasp.transfer.surface_model import SurfaceModel

SURFACE_BAND_UNITS = 0.02  # |sdf| below this counts as on the model's surface
QUERY_POINTS = 20000  # uniform queries in the sphere to find surface points


def model_surface_points(sm: SurfaceModel, radius_units: float, n: int, seed: int = 0) -> np.ndarray:
    """(<= n, 3) points on the zero level set of the model (shape code 0) in A [model units]."""
    g = torch.Generator().manual_seed(seed)
    u = torch.randn(QUERY_POINTS, 3, generator=g)
    r = radius_units * torch.rand(QUERY_POINTS, 1, generator=g) ** (1 / 3)
    pts = u / u.norm(dim=1, keepdim=True) * r
    with torch.no_grad():
        sdf = sm.net(torch.zeros(1, sm.net.cfg.code_dim), pts[None], None)[0].reshape(-1)
    keep = pts[sdf.abs() < SURFACE_BAND_UNITS].numpy()
    return keep[:n]


class FitTracer:
    """Snapshot callback: draws each live candidate's model surface in W at the current step."""

    def __init__(self, trace, entity: str, sm: SurfaceModel, T_W_C: np.ndarray, surface_A_units: np.ndarray):
        self.trace, self.entity, self.sm = trace, entity, sm
        self.T_W_C, self.pts = T_W_C, surface_A_units
        self.drawn: set[int] = set()

    def __call__(self, step: int, H_A_C: torch.Tensor, alive: torch.Tensor) -> None:
        mpu = self.sm.metres_per_unit
        self.trace.step(step)
        for k in range(len(H_A_C)):
            name = f"{self.entity}/fit/candidate_{k:02d}"
            if not bool(alive[k]):
                if k in self.drawn:  # pruned: clear it
                    self.trace.points(name, np.zeros((0, 3)))
                    self.drawn.discard(k)
                continue
            T_W_A = self.T_W_C[k] @ units_to_metres(np.linalg.inv(H_A_C[k].double().numpy()), mpu)
            P = transform_points(T_W_A, self.pts * mpu)
            self.trace.points(name, P, radius=0.0008)
            self.drawn.add(k)
