"""Candidate frames around an object from the demonstrated object-level grasp location.

The demonstration T_O_D sits at some height above the anchor's table plane and some
horizontal offset from the vertical axis through the anchor's centroid. Candidates put the
same frame at the same (size-scaled) height and offset around the new cloud's vertical
axis, turned about it by yaw angles (paper: 12 at 30 deg): the object's yaw is unknown.
"""

from __future__ import annotations

import numpy as np

from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.transfer.cloud import CloudFeatures
from surfgrasp.transfer.config import CandidateConfig


def demo_offset(T_O_D: np.ndarray, anchor: CloudFeatures | None) -> tuple[np.ndarray, float]:
    """(horizontal offset (2,) from the anchor's centroid, height above its bottom) [m]."""
    t = np.asarray(T_O_D, float)[:3, 3]
    if anchor is None:  # O's origin is the footprint centre on the resting plane
        return t[:2].copy(), float(t[2])
    return t[:2] - anchor.centroid_xy, float(t[2] - anchor.bottom_z)


def size_ratios(cloud: CloudFeatures, anchor: CloudFeatures | None, cfg: CandidateConfig) -> tuple[float, float]:
    """(radial, height) size of the cloud relative to the anchor's (1, 1 when unknown)."""
    if anchor is None or not cfg.scale_by_size:
        return 1.0, 1.0
    return cloud.radial_size / anchor.radial_size, cloud.height / anchor.height


def yaw_angles(cfg: CandidateConfig) -> np.ndarray:
    """(K,) candidate yaws [rad]."""
    return np.radians(cfg.yaw_offset_deg + cfg.yaw_step_deg * np.arange(cfg.count))


def ring_candidates(T_O_D: np.ndarray, anchor: CloudFeatures | None, cloud: CloudFeatures,
                    cfg: CandidateConfig) -> np.ndarray:
    """Candidate frames T_W_C (K, 4, 4) in metres: the demo frame carried around the cloud."""
    offset, height = demo_offset(T_O_D, anchor)
    r_ratio, h_ratio = size_ratios(cloud, anchor, cfg)
    T_Ohat_C = np.asarray(T_O_D, float).copy()
    T_Ohat_C[:2, 3] = offset * r_ratio
    T_Ohat_C[2, 3] = height * h_ratio
    base = np.eye(4)
    base[:2, 3], base[2, 3] = cloud.centroid_xy, cloud.bottom_z
    return np.stack([base @ yaw_T(a) @ T_Ohat_C for a in yaw_angles(cfg)])


def metres_to_units(T: np.ndarray, metres_per_unit: float) -> np.ndarray:
    """Poses (..., 4, 4) acting on metres re-expressed on model units (translation / mpu)."""
    out = np.array(T, dtype=np.float64)
    out[..., :3, 3] /= metres_per_unit
    return out
