"""Ablation ``candidates-only``: the initial candidate frames, without any fitting.

Each candidate puts the demonstrated local surface (the anchor's surface points within the
model's sphere around the demo frame D = A; without an anchor mesh, the model's zero level
set with shape code 0) where the candidate frame puts A; the candidate whose surface lies
closest to the cloud (mean nearest-neighbour distance) gives the grasp ``T_W_G = T_W_C T_A_G``. What the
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
MAX_POINTS = 1000  # the anchor's points are a random sample: the first ones are a uniform subset


def candidate_distances(T_W_C: np.ndarray, surface_A_m: np.ndarray, cloud_W: np.ndarray) -> np.ndarray:
    """(K,) mean distance [m] from each candidate's placed model surface (P, 3) to the cloud."""
    placed = np.einsum("kij,pj->kpi", T_W_C[:, :3, :3], surface_A_m) + T_W_C[:, None, :3, 3]
    d = cKDTree(cloud_W).query(placed.reshape(-1, 3))[0]
    return d.reshape(len(T_W_C), -1).mean(1)


def demo_surface(sm: SurfaceModel, radius_units: float, model_points_A_units: np.ndarray) -> np.ndarray:
    """(P, 3) points of the demonstrated local surface in A [m]: the anchor's surface within
    the sphere around D (A = D), else the model's zero level set."""
    if sm.anchor_points is not None:
        T_D_O = np.linalg.inv(sm.T_O_D)
        pts = sm.anchor_points @ T_D_O[:3, :3].T + T_D_O[:3, 3]
        pts = pts[np.linalg.norm(pts, axis=1) <= radius_units * sm.metres_per_unit][:MAX_POINTS]
        if len(pts):
            return pts
    if len(model_points_A_units) == 0:
        raise ValueError(
            f"{sm.surface} model: no anchor mesh and no model surface inside its sphere "
            "for the candidates-only ablation"
        )
    return np.asarray(model_points_A_units, float) * sm.metres_per_unit


def transfer_candidates_only(
    sm: SurfaceModel,
    cloud_W: np.ndarray,
    cfg: TransferConfig,
    model_points_A_units: np.ndarray,
    pregrasp_offset_m: float,
) -> GraspResult:
    """The best unfitted candidate's grasp on a cloud (N, 3) in W [m]; ``model_points_A_units``
    (P, 3): the model's surface in A [model units] (tracing.model_surface_points), used
    only without an anchor mesh."""
    t0 = time.perf_counter()
    T_W_C = candidate_frames(
        sm.T_O_D, sm.T_A_G, sm.anchor_features, sm.anchor_points, cloud_W, cfg.candidates
    )
    dist = candidate_distances(T_W_C, demo_surface(sm, cfg.fit.sphere_radius, model_points_A_units), cloud_W)
    j = int(np.argmin(dist))
    T_W_G = T_W_C[j] @ sm.T_A_G
    res = GraspResult(
        METHOD,
        sm.surface,
        T_W_G,
        pregrasp(T_W_G, pregrasp_offset_m),
        min(sm.opening_m, cfg.max_opening_m),
        float(dist[j] / sm.metres_per_unit),
        True,
        time.perf_counter() - t0,
        {"candidate": j, "candidates": len(T_W_C)},
    )
    return with_cloud_opening(res, cloud_W, cfg.opening, cfg.max_opening_m)
