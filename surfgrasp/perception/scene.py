"""One object out of a raw tabletop cloud: table plane removal, clustering, selection.

A scene cloud (world frame W, metres, z roughly up) holds the table and several objects.
The table is the dominant plane (Open3D RANSAC ``segment_plane``) whose normal is within
``max_tilt_deg`` of +z; the points above it are clustered by DBSCAN; the object is the
largest cluster, or the one nearest a given point. The object's points are returned in a
frame P with z along the plane normal and the origin on the plane, which is the upright
frame that grasp transfer expects (surfgrasp/transfer/cloud.py); ``T_W_P`` maps a grasp
found in P back into W.

The depth-image variant back-projects a metric depth image through pinhole intrinsics
(the pixel convention of surfgrasp/sim/camera.py) and an optional T_world_camera first.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import SceneConfig

__all__ = ["SceneConfig", "SceneError", "SceneObject", "scene_object_from_files", "segment_scene"]


class SceneError(ValueError):
    """A scene from which no object can be taken (no table plane, no cluster, bad file)."""


@dataclass
class SceneObject:
    """The chosen object of a scene."""

    points_P: np.ndarray  # (M, 3) the object's points in P (z along the plane normal, table at z=0)
    T_W_P: np.ndarray  # (4, 4) maps P into W
    plane_W: np.ndarray  # (4,) table plane a, b, c, d in W with (a, b, c) the unit up normal
    cluster_sizes: list[int]  # points per object cluster, largest first (after downsampling)
    chosen: int  # index of the chosen cluster in cluster_sizes
    points_W: np.ndarray  # (M, 3) the same points in W

    def to_world(self, T_P_X: np.ndarray) -> np.ndarray:
        """A pose found in P (a grasp, a pre-grasp) as T_W_X."""
        return self.T_W_P @ np.asarray(T_P_X, dtype=np.float64)

    def summary(self) -> dict:
        """JSON-ready description (for the CLI's output)."""
        tilt = float(np.degrees(np.arccos(np.clip(self.plane_W[2], -1.0, 1.0))))
        return {
            "clusters": list(self.cluster_sizes),
            "chosen": int(self.chosen),
            "object_points": len(self.points_P),
            "plane_tilt_deg": round(tilt, 3),
            "plane_height_m": round(float(-self.plane_W[3]), 6),
        }


def segment_scene(
    points_W: np.ndarray, cfg: SceneConfig | None = None, near_W: np.ndarray | None = None
) -> SceneObject:
    """The object of a scene cloud (N, 3) in W: largest cluster, or the one nearest ``near_W`` (3,)."""
    import open3d as o3d

    cfg = cfg or SceneConfig()
    pts = np.asarray(points_W, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 3:
        raise SceneError(f"scene cloud: expected (N, 3) points with N >= 3, got shape {pts.shape}")
    pts = pts[np.isfinite(pts).all(axis=1)]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    if cfg.voxel_m > 0:
        pcd = pcd.voxel_down_sample(cfg.voxel_m)
    pts = np.asarray(pcd.points)
    plane = table_plane(pcd, cfg)
    height = pts @ plane[:3] + plane[3]
    above = pts[height > cfg.min_height_m]
    if len(above) < cfg.min_object_points:
        raise SceneError(
            f"scene cloud: only {len(above)} points above the table plane "
            f"(at least {cfg.min_object_points} needed for an object)"
        )
    labels = np.asarray(
        o3d.geometry.PointCloud(o3d.utility.Vector3dVector(above)).cluster_dbscan(
            cfg.cluster_eps_m, cfg.cluster_min_points
        )
    )
    ids, sizes = np.unique(labels[labels >= 0], return_counts=True)
    order = np.argsort(-sizes, kind="stable")
    ids, sizes = ids[order], sizes[order]
    keep = sizes >= cfg.min_object_points
    ids, sizes = ids[keep], sizes[keep]
    if len(ids) == 0:
        raise SceneError(
            f"scene cloud: no cluster of at least {cfg.min_object_points} points above the table"
        )
    chosen = (
        0 if near_W is None else _nearest_cluster(above, labels, ids, np.asarray(near_W, dtype=np.float64))
    )
    obj_W = with_base(
        above[labels == ids[chosen]],
        pts[(height > cfg.base_height_m) & (height <= cfg.min_height_m)],
        cfg.cluster_eps_m,
    )
    T_W_P = plane_frame(plane, obj_W.mean(axis=0))
    T_P_W = np.linalg.inv(T_W_P)
    obj_P = obj_W @ T_P_W[:3, :3].T + T_P_W[:3, 3]
    return SceneObject(obj_P, T_W_P, plane, sizes.tolist(), int(chosen), obj_W)


def with_base(obj_W: np.ndarray, low_W: np.ndarray, eps_m: float) -> np.ndarray:
    """The object's points plus the low points (near the table) within ``eps_m`` of them.

    Clustering starts clear of the table so that the table's noise cannot bridge two
    objects; the object's base is then taken back, so its lowest point lies on the table,
    as in the scans the transfer was tuned on.
    """
    from scipy.spatial import cKDTree

    if len(low_W) == 0:
        return obj_W
    d, _ = cKDTree(obj_W).query(low_W, distance_upper_bound=eps_m)
    return np.vstack([obj_W, low_W[np.isfinite(d)]])


def scene_object_from_files(
    *,
    scene: Path | None = None,
    depth: Path | None = None,
    intrinsics: Path | None = None,
    T_world_camera: Path | None = None,
    near: str | None = None,
    cfg: SceneConfig | None = None,
    max_points: int | None = None,
) -> SceneObject:
    """The object of a scene given as a cloud file (PLY/PCD/NPY) or a depth PNG + intrinsics
    JSON [+ T_world_camera JSON]; ``near`` is "x,y,z" in W (metres); a cloud file announcing
    more than ``max_points`` is refused before it is read. SceneError names the bad input."""
    if (scene is None) == (depth is None):
        raise SceneError("give a scene cloud or a depth image, not both and not neither")
    if depth is not None:
        if intrinsics is None:
            raise SceneError(f"{depth}: a depth image needs intrinsics (a JSON with fx, fy, cx, cy)")
        img, K, T = read_depth_inputs(depth, intrinsics, T_world_camera)
        points = depth_to_points(img, K, T)
        if len(points) == 0:
            raise SceneError(f"{depth}: no valid (positive, finite) depth pixels")
    else:
        from surfgrasp.transfer.cloud import CloudError, read_cloud

        try:
            points = read_cloud(Path(scene), max_points)
        except CloudError as err:
            raise SceneError(str(err)) from err
    return segment_scene(points, cfg, parse_near(near) if near is not None else None)


def parse_near(text: str) -> np.ndarray:
    """(3,) point from "x,y,z" (metres); SceneError otherwise."""
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not np.all(np.isfinite(values)):
        raise SceneError(f"--near {text!r}: expected three numbers x,y,z in metres, e.g. 0.1,0,0.05")
    return np.array(values)


def ransac_plane(points: np.ndarray, distance_m: float, iterations: int, seed: int) -> np.ndarray:
    """(4,) plane a, b, c, d (unit normal) of the most points within ``distance_m``: RANSAC
    over ``iterations`` seeded 3-point samples, refined by least squares on its inliers.
    Open3D's ``segment_plane`` is not reproducible run to run even with its seed set (its
    samples are drawn in parallel), so a scan's cloud would change between runs."""
    rng = np.random.default_rng(seed)
    best, best_count = None, -1
    for _ in range(iterations):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            continue
        n /= norm
        count = int(np.count_nonzero(np.abs((points - a) @ n) <= distance_m))
        if count > best_count:
            best, best_count = np.append(n, -n @ a), count
    if best is None:
        raise SceneError("scene cloud: its points are collinear, no plane through them")
    inliers = points[np.abs(points @ best[:3] + best[3]) <= distance_m]
    centre = inliers.mean(axis=0)
    n = np.linalg.svd(inliers - centre, full_matrices=False)[2][-1]  # least-squares normal
    return np.append(n, -n @ centre)


def table_plane(pcd, cfg: SceneConfig) -> np.ndarray:
    """(4,) plane a, b, c, d (unit normal pointing up, +z side) of the dominant near-horizontal plane."""
    pts = np.asarray(pcd.points, dtype=np.float64)
    if len(pts) < 3:
        raise SceneError("scene cloud: fewer than 3 points after downsampling")
    plane = ransac_plane(pts, cfg.plane_distance_m, cfg.plane_iterations, cfg.seed)
    if plane[2] < 0:
        plane = -plane
    tilt = np.degrees(np.arccos(np.clip(plane[2], -1.0, 1.0)))
    if tilt > cfg.max_tilt_deg:
        raise SceneError(
            f"scene cloud: the dominant plane is tilted {tilt:.1f} deg from +z "
            f"(at most {cfg.max_tilt_deg} allowed: give the cloud in a z-up world frame)"
        )
    return plane


def plane_frame(plane: np.ndarray, above_W: np.ndarray) -> np.ndarray:
    """T_W_P: z the plane's up normal, x world +x projected on the plane, origin below ``above_W``."""
    z = plane[:3] / np.linalg.norm(plane[:3])
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, np.cross(z, x), z
    T[:3, 3] = above_W - (above_W @ z + plane[3]) * z
    return T


def _nearest_cluster(points: np.ndarray, labels: np.ndarray, ids: np.ndarray, near: np.ndarray) -> int:
    if near.shape != (3,) or not np.all(np.isfinite(near)):
        raise SceneError(f"near point: expected 3 finite coordinates x,y,z, got {near.tolist()}")
    dists = [np.linalg.norm(points[labels == i] - near, axis=1).min() for i in ids]
    return int(np.argmin(dists))


def depth_to_points(
    depth_m: np.ndarray, K: np.ndarray, T_W_Cam: np.ndarray | None = None, max_depth_m: float = np.inf
) -> np.ndarray:
    """(M, 3) W points of the valid pixels (0 < depth < max_depth_m) of a metric depth image (H, W).

    Camera frame as in surfgrasp/sim/camera.py (OpenCV: +z optical axis, pixel centres at +0.5).
    """
    depth_m = np.asarray(depth_m, dtype=np.float64)
    if depth_m.ndim != 2:
        raise SceneError(f"depth image: expected a 2-D image, got shape {depth_m.shape}")
    v, u = np.nonzero(np.isfinite(depth_m) & (depth_m > 0) & (depth_m < max_depth_m))
    z = depth_m[v, u]
    pts = np.stack([(u + 0.5 - K[0, 2]) * z / K[0, 0], (v + 0.5 - K[1, 2]) * z / K[1, 1], z], axis=1)
    if T_W_Cam is not None:
        pts = pts @ T_W_Cam[:3, :3].T + T_W_Cam[:3, 3]
    return pts


def read_depth_inputs(
    depth_png: Path, intrinsics_json: Path, T_json: Path | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(depth (H, W) metres, K (3, 3), T_W_Cam (4, 4) or None) from files.

    The PNG holds depth in ``depth_scale`` units per metre (16-bit millimetres: 1000);
    the intrinsics JSON has fx, fy, cx, cy and optionally depth_scale (default 1000);
    the pose JSON has T_world_camera as a 4x4 row-major list.
    """
    K, scale = read_intrinsics(Path(intrinsics_json))
    depth_png = Path(depth_png)
    if not depth_png.is_file():
        raise SceneError(f"{depth_png}: no such depth image")
    from PIL import Image

    try:
        raw = np.asarray(Image.open(depth_png), dtype=np.float64)
    except (OSError, ValueError) as exc:
        raise SceneError(f"{depth_png}: unreadable depth image ({exc})") from exc
    if raw.ndim != 2:
        raise SceneError(f"{depth_png}: depth image must have one channel, got shape {raw.shape}")
    T = read_pose(Path(T_json)) if T_json is not None else None
    return raw / scale, K, T


def read_intrinsics(path: Path) -> tuple[np.ndarray, float]:
    """(K (3, 3), depth_scale) from a JSON with fx, fy, cx, cy [, depth_scale]."""
    data = _read_json(path)
    try:
        fx, fy, cx, cy = (float(data[k]) for k in ("fx", "fy", "cx", "cy"))
        scale = float(data.get("depth_scale", 1000.0))
    except (KeyError, TypeError, ValueError) as exc:
        raise SceneError(
            f"{path}: intrinsics need numbers fx, fy, cx, cy (and optional depth_scale); "
            f"got keys {sorted(data) if isinstance(data, dict) else type(data).__name__}"
        ) from exc
    if fx <= 0 or fy <= 0 or scale <= 0:
        raise SceneError(f"{path}: fx, fy and depth_scale must be positive, got {fx}, {fy}, {scale}")
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]), scale


def read_pose(path: Path) -> np.ndarray:
    """T_world_camera (4, 4) from a JSON {"T_world_camera": 4x4 row-major} or a bare 4x4 list."""
    data = _read_json(path)
    T = np.asarray(data.get("T_world_camera") if isinstance(data, dict) else data, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise SceneError(f"{path}: T_world_camera must be a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if (
        not np.allclose(R @ R.T, np.eye(3), atol=1e-4)
        or np.linalg.det(R) < 0
        or not np.allclose(T[3], [0, 0, 0, 1])
    ):
        raise SceneError(f"{path}: T_world_camera is not a rigid transform (rotation and last row 0 0 0 1)")
    return T


def _read_json(path: Path):
    if not path.is_file():
        raise SceneError(f"{path}: no such file")
    try:
        return json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid JSON ({exc})") from exc
