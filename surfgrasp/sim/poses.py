"""4x4 pose helpers and the PyBullet boundary (xyzw quaternions, (pos, orn) tuples)."""

import numpy as np
from scipy.spatial.transform import Rotation


def trans(x: float, y: float, z: float) -> np.ndarray:
    """Pure translation (metres) as a 4x4 matrix."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def from_pb(pos, orn_xyzw) -> np.ndarray:
    """PyBullet (position, xyzw quaternion) -> 4x4 matrix T_parent_child."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(np.asarray(orn_xyzw, dtype=float)).as_matrix()
    T[:3, 3] = pos
    return T


def to_pb(T: np.ndarray) -> tuple[list[float], list[float]]:
    """4x4 matrix -> PyBullet (position list, xyzw quaternion list)."""
    q = Rotation.from_matrix(np.asarray(T, dtype=float)[:3, :3]).as_quat()
    return [float(v) for v in T[:3, 3]], [float(v) for v in q]


def inv(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    R, t = T[:3, :3], T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ t
    return Ti


def grasp_frame(approach, closing, origin) -> np.ndarray:
    """T_X_G of a grasp frame from its approach axis (+z of G), closing axis (+y of G) and
    origin, all in a frame X; x = y cross z. The closing axis is orthogonalised to z."""
    z = np.asarray(approach, dtype=float)
    z = z / np.linalg.norm(z)
    y = np.asarray(closing, dtype=float)
    y = y - (y @ z) * z
    y /= np.linalg.norm(y)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = np.cross(y, z), y, z, origin
    return T
