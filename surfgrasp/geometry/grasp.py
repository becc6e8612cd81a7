"""Grasp-pose helpers: rigid parts of similarity transforms, symmetric grasp errors."""

from __future__ import annotations

import numpy as np

from surfgrasp.geometry.transforms import rotation_error, translation_error

# The Panda hand looks the same after a half turn about its approach axis (the two
# fingers swap), so a grasp and its flipped twin are the same grasp.
FLIP_Z = np.diag([-1.0, -1.0, 1.0, 1.0])


def nearest_rotation(M: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) closest to M in Frobenius norm (polar decomposition by SVD)."""
    U, _, Vt = np.linalg.svd(np.asarray(M, dtype=np.float64))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def rigid_part(T: np.ndarray) -> np.ndarray:
    """A 4x4 similarity/affine pose with its linear part replaced by the nearest rotation.

    Used when a learned scale code sits inside a transform that must place a gripper:
    the origin moves with the scale, the axes stay orthonormal.
    """
    out = np.array(T, dtype=np.float64)
    out[:3, :3] = nearest_rotation(out[:3, :3])
    return out


def units_to_metres(T_units: np.ndarray, metres_per_unit: float) -> np.ndarray:
    """Re-express a transform acting on model-unit points as one acting on metres."""
    S = np.diag([metres_per_unit] * 3 + [1.0])
    S_inv = np.diag([1.0 / metres_per_unit] * 3 + [1.0])
    return S @ np.asarray(T_units, dtype=np.float64) @ S_inv


def grasp_errors(T_est: np.ndarray, T_true: np.ndarray, symmetric: bool = True) -> tuple[float, float]:
    """(position error [m], orientation error [rad]) between two gripper poses.

    With ``symmetric`` the error is the smaller one over the hand's half-turn symmetry.
    """
    pos = float(translation_error(T_est, T_true))
    rot = float(rotation_error(T_est, T_true))
    if symmetric:
        rot = min(rot, float(rotation_error(T_est @ FLIP_Z, T_true)))
    return pos, rot
