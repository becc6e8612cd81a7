"""Baselines (docs/method.md#baselines): naive transfer and NOCS-based transfer.

- naive: the anchor's demonstrated grasp T_O_D reused unchanged in an object frame
  estimated from the cloud alone: origin below the centroid on the resting plane, yaw 0
  (no orientation knowledge).
- NOCS: the cloud, turned into the canonical orientation given the true yaw plus an error,
  is normalised into the unit cube by its min/max; the grasp defined in that normalised
  frame on the representative instance (the anchor) is reused. One isotropic scale (the
  largest side) keeps the grasp's axes orthonormal.
"""

from __future__ import annotations

import time

import numpy as np

from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.transfer.cloud import cloud_features
from surfgrasp.transfer.result import GraspResult, pregrasp
from surfgrasp.transfer.surface_model import SurfaceModel


def naive_frame(cloud_W: np.ndarray) -> np.ndarray:
    """T_W_Ohat (4, 4): the centroid's foot on the resting plane, axes of W."""
    f = cloud_features(cloud_W)
    T = np.eye(4)
    T[:2, 3], T[2, 3] = f.centroid_xy, f.bottom_z
    return T


def transfer_naive(sm: SurfaceModel, cloud_W: np.ndarray, pregrasp_offset_m: float) -> GraspResult:
    t0 = time.perf_counter()
    T_W_G = naive_frame(cloud_W) @ sm.T_O_D @ sm.T_A_G
    return GraspResult("naive", sm.surface, T_W_G, pregrasp(T_W_G, pregrasp_offset_m), sm.opening_m,
                       float("nan"), True, time.perf_counter() - t0)


def unit_cube_frame(points: np.ndarray) -> tuple[np.ndarray, float]:
    """(min corner (3,), side length): p_N = (p - lo) / side maps the points into [0, 1]^3."""
    lo, hi = points.min(0), points.max(0)
    return lo, float((hi - lo).max())


def nocs_grasp_in_unit_cube(sm: SurfaceModel) -> np.ndarray:
    """The representative's grasp in its normalised frame N (translation in cube units)."""
    if sm.anchor_points is None:
        raise ValueError(f"NOCS needs the representative's ({sm.anchor}) mesh to normalise its grasp")
    lo, side = unit_cube_frame(sm.anchor_points)
    T_N_G = sm.T_O_D @ sm.T_A_G
    T_N_G = T_N_G.copy()
    T_N_G[:3, 3] = (T_N_G[:3, 3] - lo) / side
    return T_N_G


def transfer_nocs(sm: SurfaceModel, cloud_W: np.ndarray, yaw_true_rad: float, yaw_error_deg: float,
                  pregrasp_offset_m: float) -> GraspResult:
    """NOCS transfer given the canonical yaw with an error [deg] (about the cloud's centroid)."""
    t0 = time.perf_counter()
    c = np.append(cloud_features(cloud_W).centroid_xy, 0.0)
    R = yaw_T(yaw_true_rad + np.radians(yaw_error_deg))
    T_W_Oc = R.copy()
    T_W_Oc[:3, 3] = c  # canonical orientation, origin under the centroid
    pts_Oc = (cloud_W - c) @ R[:3, :3]
    lo, side = unit_cube_frame(pts_Oc)
    T_N = nocs_grasp_in_unit_cube(sm)
    T_Oc_G = T_N.copy()
    T_Oc_G[:3, 3] = lo + side * T_N[:3, 3]
    T_W_G = T_W_Oc @ T_Oc_G
    scale = side / unit_cube_frame(sm.anchor_points)[1]
    return GraspResult(f"nocs_{yaw_error_deg:g}deg", sm.surface, T_W_G, pregrasp(T_W_G, pregrasp_offset_m),
                       sm.opening_m * scale, float("nan"), True, time.perf_counter() - t0,
                       {"yaw_error_deg": float(yaw_error_deg)})
