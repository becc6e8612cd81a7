"""Candidate frames on a cloud from the demonstrated object-level grasp location.

Four patterns (``CandidateConfig.pattern``; a Table 3 row may choose its own):

- ``ring``: the demonstration T_O_D sits at some height above the anchor's table plane and
  some horizontal offset from the vertical axis through the anchor's centroid. Candidates
  put the same frame at the same (size-scaled) height and offset around the new cloud's
  vertical axis, turned about it by yaw angles (paper: 12 at 30 deg): the object's yaw is
  unknown.
- ``side``: the ring, each candidate then slid along its approach so that its origin lies
  as far behind the first material on its approach line as the demo's origin lies behind
  the anchor's surface (at most half the material's depth along the line). On an object
  much longer than the anchor (a 20 cm box for a model demonstrated on a 2.6 cm cylinder)
  the centroid is far from any graspable end; the surface is not.
- ``radial``: the ring, each candidate then slid horizontally along its line from the
  cloud's vertical axis to the nearest material at its own height (within
  ``surface_band_m`` of the line in width and height), centred on that material and
  turned to face it square (its normal from the points within twice that distance). A rim
  that is not centred on the object's axis (a headphone's ear cup beside the headband) is
  then met wherever the ring crosses its cup, instead of the ring passing over the cup's
  open middle.
- ``top``: for categories whose grasped part is the object's top (a bag's strap apex), the
  demo frame is turned so the hand approaches straight down, put at the cloud's highest
  point (as deep below it as the demo's origin lies behind the anchor's surface) and turned
  about the vertical by the same yaw angles.
"""

from __future__ import annotations

import numpy as np

from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.transfer.cloud import CloudFeatures, cloud_features
from surfgrasp.transfer.config import CandidateConfig


def demo_offset(T_O_D: np.ndarray, anchor: CloudFeatures | None) -> tuple[np.ndarray, float]:
    """(horizontal offset (2,) from the anchor's centroid, height above its bottom) [m]."""
    t = np.asarray(T_O_D, float)[:3, 3]
    if anchor is None:  # O's origin is the footprint centre on the resting plane
        return t[:2].copy(), float(t[2])
    return t[:2] - anchor.centroid_xy, float(t[2] - anchor.bottom_z)


def relative_size(cloud: CloudFeatures, anchor: CloudFeatures) -> tuple[float, float]:
    """(radial, height) size of the cloud relative to the anchor's."""
    return cloud.radial_size / anchor.radial_size, cloud.height / anchor.height


def size_ratios(
    cloud: CloudFeatures, anchor: CloudFeatures | None, cfg: CandidateConfig
) -> tuple[float, float]:
    """The candidates' placement ratios: :func:`relative_size`, or (1, 1) when the anchor's
    size is unknown or ``cfg.scale_by_size`` is off."""
    if anchor is None or not cfg.scale_by_size:
        return 1.0, 1.0
    return relative_size(cloud, anchor)


def yaw_angles(cfg: CandidateConfig) -> np.ndarray:
    """(K,) candidate yaws [rad]."""
    return np.radians(cfg.yaw_offset_deg + cfg.yaw_step_deg * np.arange(cfg.count))


def ring_candidates(
    T_O_D: np.ndarray, anchor: CloudFeatures | None, cloud: CloudFeatures, cfg: CandidateConfig
) -> np.ndarray:
    """Candidate frames T_W_C (K, 4, 4) in metres: the demo frame carried around the cloud."""
    offset, height = demo_offset(T_O_D, anchor)
    r_ratio, h_ratio = size_ratios(cloud, anchor, cfg)
    T_Ohat_C = np.asarray(T_O_D, float).copy()
    T_Ohat_C[:2, 3] = offset * r_ratio
    T_Ohat_C[2, 3] = height * h_ratio
    base = np.eye(4)
    base[:2, 3], base[2, 3] = cloud.centroid_xy, cloud.bottom_z
    return np.stack([base @ yaw_T(a) @ T_Ohat_C for a in yaw_angles(cfg)])


def minimal_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) that turns direction ``a`` (3,) into ``b`` (3,)."""
    a, b = np.asarray(a, float) / np.linalg.norm(a), np.asarray(b, float) / np.linalg.norm(b)
    v, c = np.cross(a, b), float(a @ b)
    if c < -1.0 + 1e-9:  # opposite: half turn about any axis normal to a
        n = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        n /= np.linalg.norm(n)
        return 2.0 * np.outer(n, n) - np.eye(3)
    V = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + V + V @ V / (1.0 + c)


def approach_direction(T_O_D: np.ndarray, T_A_G: np.ndarray) -> np.ndarray:
    """(3,) unit approach (+z of G) of the demonstrated grasp, in O (A = D)."""
    z = (np.asarray(T_O_D, float) @ np.asarray(T_A_G, float))[:3, 2]
    return z / np.linalg.norm(z)


def line_coordinates(
    points: np.ndarray, origin: np.ndarray, direction: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) relative to the line through ``origin`` along unit ``direction``:
    (position along it (N,), offset from it (N, 3), normal to ``direction``)."""
    d = points - origin
    along = d @ direction
    return along, d - along[:, None] * direction


def demo_depth(
    T_O_D: np.ndarray, T_A_G: np.ndarray, anchor_points: np.ndarray | None, radius_m: float
) -> float:
    """How far [m] the demo origin lies behind the first material on its approach: the
    farthest anchor surface point before the origin within ``radius_m`` of the approach
    line (0 when the anchor is unknown or nothing lies there)."""
    if anchor_points is None:
        return 0.0
    along, offset = line_coordinates(
        np.asarray(anchor_points, float), np.asarray(T_O_D, float)[:3, 3], approach_direction(T_O_D, T_A_G)
    )
    before = (along < 0) & (np.linalg.norm(offset, axis=1) <= radius_m)
    return float(-along[before].min()) if before.any() else 0.0


def top_point(cloud_W: np.ndarray, band_m: float) -> np.ndarray:
    """(3,) the cloud's highest point: x, y the mean of the points within ``band_m`` of the
    top (robust to one noisy point), z the top."""
    z = cloud_W[:, 2]
    top = z.max()
    return np.append(cloud_W[z >= top - band_m, :2].mean(0), top)


def top_candidates(
    T_O_D: np.ndarray,
    T_A_G: np.ndarray,
    anchor_points: np.ndarray | None,
    cloud_W: np.ndarray,
    cfg: CandidateConfig,
) -> np.ndarray:
    """Candidate frames T_W_C (K, 4, 4) in metres: the demo frame approaching straight down
    at the cloud's highest point, turned about the vertical by the candidate yaws."""
    R_down = (
        minimal_rotation(approach_direction(T_O_D, T_A_G), np.array([0.0, 0.0, -1.0]))
        @ np.asarray(T_O_D, float)[:3, :3]
    )
    origin = top_point(cloud_W, cfg.surface_band_m)
    origin[2] -= demo_depth(T_O_D, T_A_G, anchor_points, cfg.surface_band_m)
    T_C = np.eye(4)
    T_C[:3, :3] = R_down
    base = np.eye(4)
    base[:3, 3] = origin
    return np.stack([base @ yaw_T(a) @ T_C for a in yaw_angles(cfg)])


def material_on_line(
    cloud_W: np.ndarray, origin: np.ndarray, direction: np.ndarray, radius_m: float
) -> tuple[float, float] | None:
    """(first, last) positions [m] along ``direction`` from ``origin`` of the cloud points
    within ``radius_m`` of that line; None when no point lies there."""
    along, offset = line_coordinates(cloud_W, origin, direction)
    near = np.linalg.norm(offset, axis=1) <= radius_m
    return (float(along[near].min()), float(along[near].max())) if near.any() else None


def side_candidates(
    T_O_D: np.ndarray,
    T_A_G: np.ndarray,
    anchor: CloudFeatures | None,
    anchor_points: np.ndarray | None,
    cloud_W: np.ndarray,
    cfg: CandidateConfig,
) -> np.ndarray:
    """Candidate frames T_W_C (K, 4, 4) [m]: the ring, each slid along its approach to the
    demo's depth behind the first material met (unchanged where its line meets none)."""
    T = ring_candidates(T_O_D, anchor, cloud_features(cloud_W, cfg.size_quantile), cfg)
    depth = demo_depth(T_O_D, T_A_G, anchor_points, cfg.surface_band_m)
    for T_k in T:
        a = (T_k @ np.asarray(T_A_G, float))[:3, 2]
        span = material_on_line(cloud_W, T_k[:3, 3], a, cfg.surface_band_m)
        if span is not None:
            first, last = span
            T_k[:3, 3] += (first + min(depth, 0.5 * (last - first))) * a
    return T


def horizontal_normal(points_xy: np.ndarray, toward: np.ndarray) -> np.ndarray | None:
    """(2,) unit normal of the curve a set of horizontal positions (M, 2) traces (the
    direction of least spread), turned to point along ``toward`` (2,); None when too few."""
    if len(points_xy) < 3:
        return None
    q = points_xy - points_xy.mean(0)
    w, v = np.linalg.eigh(q.T @ q)
    if w[1] <= 0.0:
        return None
    n = v[:, 0]
    return n if n @ toward >= 0 else -n


def radial_candidates(
    T_O_D: np.ndarray, anchor: CloudFeatures | None, cloud_W: np.ndarray, cfg: CandidateConfig
) -> np.ndarray:
    """Candidate frames T_W_C (K, 4, 4) [m]: the ring, each slid along its horizontal line
    from the cloud's axis to the nearest material at its height, centred on that material
    along its horizontal normal and turned about the vertical so that its radial direction
    is that normal (unchanged where the line meets no material)."""
    feats = cloud_features(cloud_W, cfg.size_quantile)
    T = ring_candidates(T_O_D, anchor, feats, cfg)
    band = cfg.surface_band_m
    for T_k in T:
        o = T_k[:3, 3]
        u = o[:2] - feats.centroid_xy
        if np.linalg.norm(u) < 1e-9:
            continue
        u = np.append(u / np.linalg.norm(u), 0.0)
        along, lateral = line_coordinates(cloud_W, o, u)
        level = np.abs(lateral[:, 2]) <= band
        near = level & (np.linalg.norm(lateral[:, :2], axis=1) <= band)
        if not near.any():
            continue
        T_k[:3, 3] += along[near][np.argmin(np.abs(along[near]))] * u
        hood = level & (np.linalg.norm(cloud_W[:, :2] - T_k[:2, 3], axis=1) <= 2.0 * band)
        n = horizontal_normal(cloud_W[hood, :2], u[:2])
        if n is not None:  # onto the middle of the material along its normal, then square to it
            T_k[:2, 3] += ((cloud_W[hood, :2].mean(0) - T_k[:2, 3]) @ n) * n
            turn = np.arctan2(u[0] * n[1] - u[1] * n[0], u[:2] @ n)
            R = yaw_T(turn)[:3, :3]
            T_k[:3, :3] = R @ T_k[:3, :3]
    return T


PATTERNS = ("ring", "radial", "side", "top")


def candidate_frames(
    T_O_D: np.ndarray,
    T_A_G: np.ndarray,
    anchor: CloudFeatures | None,
    anchor_points: np.ndarray | None,
    cloud_W: np.ndarray,
    cfg: CandidateConfig,
) -> np.ndarray:
    """Candidate frames T_W_C (K, 4, 4) [m] of the configured pattern on a cloud (N, 3) in W."""
    if cfg.pattern == "ring":
        return ring_candidates(T_O_D, anchor, cloud_features(cloud_W, cfg.size_quantile), cfg)
    if cfg.pattern == "radial":
        return radial_candidates(T_O_D, anchor, cloud_W, cfg)
    if cfg.pattern == "side":
        return side_candidates(T_O_D, T_A_G, anchor, anchor_points, cloud_W, cfg)
    if cfg.pattern == "top":
        return top_candidates(T_O_D, T_A_G, anchor_points, cloud_W, cfg)
    raise ValueError(f"unknown candidate pattern '{cfg.pattern}' (expected one of {PATTERNS})")


def metres_to_units(T: np.ndarray, metres_per_unit: float) -> np.ndarray:
    """Poses (..., 4, 4) acting on metres re-expressed on model units (translation / mpu)."""
    out = np.array(T, dtype=np.float64)
    out[..., :3, 3] /= metres_per_unit
    return out
