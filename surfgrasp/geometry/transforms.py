"""Small numpy helpers for 4x4 homogeneous transforms (float64, column vectors).

Naming follows docs/conventions.md: ``T_a_b`` maps points in frame b into frame a.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def make_T(R: ArrayLike, t: ArrayLike) -> np.ndarray:
    """4x4 transform from a rotation (3, 3) and a translation (3,) [m]."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(t, dtype=float)
    return T


def transform_points(T: ArrayLike, points: ArrayLike) -> np.ndarray:
    """Points (N, 3) of frame b mapped into frame a by ``T = T_a_b`` (4, 4): ``R p + t``."""
    T = np.asarray(T)  # no cast: the result has the dtype the operands give
    return np.asarray(points) @ T[:3, :3].T + T[:3, 3]


def invert_T(T: ArrayLike) -> np.ndarray:
    """Inverse of a rigid 4x4 transform (..., 4, 4): ``T_b_a`` from ``T_a_b``."""
    T = np.asarray(T, dtype=float)
    R = T[..., :3, :3]
    t = T[..., :3, 3]
    out = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, t)
    out[..., 3, 3] = 1.0
    return out


def rotation_error(T1: ArrayLike, T2: ArrayLike) -> np.ndarray | float:
    """Geodesic angle [rad] between the rotations of two (..., 4, 4) poses."""
    R1 = np.asarray(T1, dtype=float)[..., :3, :3]
    R2 = np.asarray(T2, dtype=float)[..., :3, :3]
    tr = np.einsum("...ji,...ji->...", R1, R2)  # trace(R1^T R2)
    return np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0))


def translation_error(T1: ArrayLike, T2: ArrayLike) -> np.ndarray | float:
    """Euclidean distance [m] between the translations of two (..., 4, 4) poses."""
    t1 = np.asarray(T1, dtype=float)[..., :3, 3]
    t2 = np.asarray(T2, dtype=float)[..., :3, 3]
    return np.linalg.norm(t1 - t2, axis=-1)


def pose_error(T1: ArrayLike, T2: ArrayLike) -> tuple[float, float]:
    """(rotation error [rad], translation error [m]) between two 4x4 poses."""
    return float(rotation_error(T1, T2)), float(translation_error(T1, T2))


def rot_z(theta: float) -> np.ndarray:
    """Yaw rotation matrix Rz(theta) (3, 3) about +z [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of(T_W_O: ArrayLike) -> float:
    """Yaw [rad] of an upright pose about +z of W."""
    T_W_O = np.asarray(T_W_O, dtype=float)
    return float(np.arctan2(T_W_O[1, 0], T_W_O[0, 0]))


def yaw_T(theta: float) -> np.ndarray:
    """4x4 transform of a pure yaw Rz(theta) [rad]."""
    return make_T(rot_z(theta), np.zeros(3))
