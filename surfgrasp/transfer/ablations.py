"""Ablation ``candidates-only``: the initial candidate frames, without any fitting.

Each candidate puts the model's own surface (its zero level set with shape code 0, points
in A) where the candidate frame puts A; the candidate whose surface lies closest to the
cloud (mean nearest-neighbour distance) gives the grasp ``T_W_G = T_W_C T_A_G``. What the
fit adds over this is what `ours` shows beyond `candidates-only` on the same objects.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial import cKDTree

from surfgrasp.transfer.candidates import candidate_frames
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.result import GraspResult, pregrasp
from surfgrasp.transfer.surface_model import SurfaceModel

METHOD = "candidates-only"


def candidate_distances(T_W_C: np.ndarray, surface_A_m: np.ndarray, cloud_W: np.ndarray) -> np.ndarray:
    """(K,) mean distance [m] from each candidate's placed model surface (P, 3) to the cloud."""
    placed = np.einsum("kij,pj->kpi", T_W_C[:, :3, :3], surface_A_m) + T_W_C[:, None, :3, 3]
    d = cKDTree(cloud_W).query(placed.reshape(-1, 3))[0]
    return d.reshape(len(T_W_C), -1).mean(1)


def transfer_candidates_only(sm: SurfaceModel, cloud_W: np.ndarray, cfg: TransferConfig, surface_A_units: np.ndarray,
                             pregrasp_offset_m: float) -> GraspResult:
    """The best unfitted candidate's grasp on a cloud (N, 3) in W [m]; ``surface_A_units``
    (P, 3): points on the model's surface in A [model units] (tracing.model_surface_points)."""
    t0 = time.perf_counter()
    if len(surface_A_units) == 0:
        raise ValueError(f"{sm.surface} model: no surface points inside its sphere for the candidates-only ablation")
    T_W_C = candidate_frames(sm.T_O_D, sm.T_A_G, sm.anchor_features, sm.anchor_points, cloud_W, cfg.candidates)
    dist = candidate_distances(T_W_C, np.asarray(surface_A_units, float) * sm.metres_per_unit, cloud_W)
    j = int(np.argmin(dist))
    T_W_G = T_W_C[j] @ sm.T_A_G
    res = GraspResult(METHOD, sm.surface, T_W_G, pregrasp(T_W_G, pregrasp_offset_m),
                      min(sm.opening_m, cfg.max_opening_m), float(dist[j] / sm.metres_per_unit), True,
                      time.perf_counter() - t0, {"candidate": j, "candidates": len(T_W_C)})
    return with_cloud_opening(res, cloud_W, cfg.opening, cfg.max_opening_m)
