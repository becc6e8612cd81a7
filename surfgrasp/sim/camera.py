"""Scanning camera: fixed viewpoints around the table, ER_TINY_RENDERER depth, an RGB-D sensor
model (axial and lateral noise, quantisation, edge dropouts: ScanConfig), back-projection to a
merged world-frame cloud, the object's points taken out of it as a robot would (the project's
scene segmentation, surfgrasp/perception/scene.py) or, with segmentation = mask, by the
simulator's segmentation mask; then outlier removal and voxel downsampling.

Camera frame Cam (OpenCV convention): +z along the optical axis (the viewing direction),
+x to the right of the image, +y down the image; pixel (u, v) = (column, row) with its centre
at (u + 0.5, v + 0.5), so p_img ~ K @ p_Cam. OpenGL's camera frame (x right, y up, looking
along -z) is T_Cam_GL = diag(1, -1, -1); it is used only to build PyBullet's view matrix.
"""

import numpy as np
import open3d as o3d
import pybullet as p
from scipy.ndimage import maximum_filter, minimum_filter

from surfgrasp.artifacts import Scan
from surfgrasp.geometry.transforms import transform_points
from surfgrasp.perception.scene import SceneError, segment_scene
from surfgrasp.sim.config import ScanConfig, Segmentation, SimConfig
from surfgrasp.sim.poses import inv
from surfgrasp.sim.scene import Scene

T_CAM_GL = np.diag([1.0, -1.0, -1.0, 1.0])
FAR_FRACTION = 0.999  # depth beyond this fraction of the far plane is background


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """T_W_Cam of a camera at eye looking at target, with up (W) pointing up the image."""
    z = (target - eye) / np.linalg.norm(target - eye)
    y = -(up - (up @ z) * z)
    y /= np.linalg.norm(y)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = np.cross(y, z), y, z, eye
    return T


def view_poses(scan_cfg: ScanConfig, table_height_m: float) -> np.ndarray:
    """(V, 4, 4) T_W_Cam of the fixed viewpoints: a ring around the table centre, plus an
    optional view from straight above. Independent of where the object is."""
    c = scan_cfg
    target = np.array([0.0, 0.0, table_height_m + c.look_at_height_m])
    poses = []
    for k in range(c.num_views):
        az = c.azimuth_offset_rad + 2 * np.pi * k / c.num_views
        offset = (
            c.ring_radius_m
            * np.array(
                [
                    np.cos(az) * np.cos(c.elevation_rad),
                    np.sin(az) * np.cos(c.elevation_rad),
                    np.sin(c.elevation_rad),
                ]
            )
            / np.cos(c.elevation_rad)
        )
        poses.append(look_at(target + offset, target, np.array([0.0, 0.0, 1.0])))
    if c.top_view:
        eye = target + np.array([0.0, 0.0, c.top_height_m])
        poses.append(look_at(eye, target, np.array([1.0, 0.0, 0.0])))
    return np.stack(poses)


def intrinsics(scan_cfg: ScanConfig) -> np.ndarray:
    """(3, 3) pinhole K of the configured image size and vertical field of view."""
    f = 0.5 * scan_cfg.height_px / np.tan(0.5 * scan_cfg.fov_y_rad)
    return np.array([[f, 0, scan_cfg.width_px / 2], [0, f, scan_cfg.height_px / 2], [0, 0, 1]])


def gl_view_matrix(T_W_Cam: np.ndarray) -> list[float]:
    """PyBullet/OpenGL view matrix (column-major 16 floats) of a camera pose."""
    T_GL_W = inv(T_W_Cam @ T_CAM_GL)
    return T_GL_W.T.reshape(-1).tolist()


def render(cid: int, T_W_Cam: np.ndarray, c: ScanConfig) -> tuple[np.ndarray, np.ndarray]:
    """(metric depth along +z of Cam (H, W) metres, segmentation body ids (H, W))."""
    proj = p.computeProjectionMatrixFOV(
        np.degrees(c.fov_y_rad), c.width_px / c.height_px, c.near_m, c.far_m, physicsClientId=cid
    )
    _, _, _, buf, seg = p.getCameraImage(
        c.width_px,
        c.height_px,
        gl_view_matrix(T_W_Cam),
        proj,
        renderer=p.ER_TINY_RENDERER,
        physicsClientId=cid,
    )
    buf = np.reshape(np.asarray(buf, dtype=np.float64), (c.height_px, c.width_px))
    # OpenGL stores non-linear depth in [0, 1]; invert the perspective depth mapping.
    depth = c.far_m * c.near_m / (c.far_m - (c.far_m - c.near_m) * buf)
    return depth, np.reshape(np.asarray(seg), (c.height_px, c.width_px))


def backproject(depth: np.ndarray, mask: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(M, 3) Cam-frame points of the masked pixels of a metric depth image."""
    v, u = np.nonzero(mask)
    z = depth[v, u]
    x = (u + 0.5 - K[0, 2]) * z / K[0, 0]
    y = (v + 0.5 - K[1, 2]) * z / K[1, 1]
    return np.stack([x, y, z], axis=1)


def axial_std(z: np.ndarray, c: ScanConfig) -> np.ndarray:
    """Axial (depth) noise std a + b (z - z0)^2 at depth z (Nguyen, Izadi and Lovell 2012)."""
    return c.axial_std_m + c.axial_std_quad_per_m * (z - c.axial_std_z0_m) ** 2


def quantise_depth(z: np.ndarray, c: ScanConfig) -> np.ndarray:
    """Depth rounded in disparity onto z = 1 / (c m), m whole: steps of c z^2 (Khoshelham and
    Elberink 2012). c = 0 leaves z as it is."""
    if c.quant_step_per_m <= 0:
        return z
    m = np.maximum(np.rint(1.0 / (c.quant_step_per_m * np.maximum(z, 1e-6))), 1.0)
    return 1.0 / (c.quant_step_per_m * m)


def depth_edges(depth: np.ndarray, c: ScanConfig) -> np.ndarray:
    """(H, W) bool: pixels whose 3x3 neighbourhood spans a depth jump above edge_jump_m."""
    span = maximum_filter(depth, size=3, mode="nearest") - minimum_filter(depth, size=3, mode="nearest")
    return span > c.edge_jump_m


def sense(
    depth: np.ndarray, valid: np.ndarray, K: np.ndarray, c: ScanConfig, rng: np.random.Generator | None
) -> tuple[np.ndarray, np.ndarray]:
    """What the RGB-D sensor returns of the ``valid`` pixels of an exact depth image: (M, 3)
    Cam-frame points and the (H, W) mask of the pixels kept. With ``c.depth_noise``: pixels
    at depth edges drop out with probability edge_dropout x min(1, f / sensor_focal_px) (the
    sensor's one-pixel band, at the render's focal length f), the depth gets Gaussian axial
    noise (axial_std) and is quantised (quantise_depth), and each back-projected point gets a
    Gaussian offset of std lateral_std_per_m * z along x and y of Cam. Without: the exact
    back-projection of every valid pixel. rng is needed only for the noise."""
    if not c.depth_noise:
        return backproject(depth, valid, K), valid
    if rng is None:
        raise ValueError("the depth noise model is on (sim.scan.depth_noise): pass a seeded numpy Generator")
    # one sensor pixel's band at each edge: the share of a render pixel it covers
    p_drop = c.edge_dropout * min(1.0, float(K[0, 0]) / c.sensor_focal_px)
    drop = depth_edges(depth, c) & (rng.random(depth.shape) < p_drop)
    keep = valid & ~drop
    z = quantise_depth(depth + rng.standard_normal(depth.shape) * axial_std(depth, c), c)
    pts = backproject(z, keep, K)
    pts[:, :2] += rng.standard_normal((len(pts), 2)) * (c.lateral_std_per_m * pts[:, 2:3])
    return pts, keep


def clean_cloud(points: np.ndarray, c: ScanConfig) -> np.ndarray:
    """Statistical outlier removal, then voxel downsampling (open3d)."""
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    if len(points) > c.outlier_neighbors:
        pcd, _ = pcd.remove_statistical_outlier(c.outlier_neighbors, c.outlier_std_ratio)
    if c.voxel_size_m > 0:
        pcd = pcd.voxel_down_sample(c.voxel_size_m)
    return np.asarray(pcd.points, dtype=np.float32)


class ScanSegmentationError(SceneError):
    """segmentation = scene found no object in the scan's views; ``scan`` is that scan with an
    empty cloud (views and true pose kept), for a caller that records the failure."""

    def __init__(self, message: str, scan: Scan):
        super().__init__(message)
        self.scan = scan


def scan_body(scene: Scene, body: int, c: ScanConfig, rng: np.random.Generator | None = None) -> Scan:
    """Scan one body of a scene from the fixed viewpoints; rng is needed only for depth noise.

    segmentation = mask: the body's pixels of the simulator's segmentation mask.
    segmentation = scene: every pixel that hit something (table included) is merged, and the
    body's points are the largest cluster above the table plane (segment_scene with
    ``c.segment``); the body's id is used only for the true pose. No pixel seen at all gives
    an empty cloud (as with the mask); pixels seen but no object found raise
    ScanSegmentationError naming the cause."""
    K = intrinsics(c)
    poses = view_poses(c, scene.cfg.table_height_m)
    by_mask = Segmentation(c.segmentation) == Segmentation.mask
    clouds = []
    for T_W_Cam in poses:
        depth, seg = render(scene.cid, T_W_Cam, c)
        valid = seg == body if by_mask else depth < FAR_FRACTION * c.far_m
        pts, _ = sense(depth, valid, K, c, rng)
        clouds.append(transform_points(T_W_Cam, pts))
    merged = np.concatenate(clouds)
    scan = Scan(
        np.zeros((0, 3), np.float32),
        np.repeat(K[None], len(poses), 0),
        poses,
        (c.width_px, c.height_px),
        scene.pose(body),
    )
    if not by_mask and len(merged) > 0:
        try:
            merged = segment_scene(merged, c.segment).points_W
        except SceneError as err:
            raise ScanSegmentationError(f"scan segmentation (sim.scan.segment): {err}", scan) from err
    scan.points = clean_cloud(merged, c)
    return scan


def scan_object(
    obj,
    yaw_rad: float = 0.0,
    sim_cfg: SimConfig | None = None,
    scan_cfg: ScanConfig | None = None,
    seed: int = 0,
) -> Scan:
    """Place an object upright at yaw_rad (as run_lift_trial does, same settled pose for
    the same inputs) and scan it. seed drives placement jitter and depth noise. With
    segmentation = scene, ScanSegmentationError when no object is found in the views."""
    sim_cfg, scan_cfg = sim_cfg or SimConfig(), scan_cfg or ScanConfig()
    rng = np.random.default_rng(seed)
    with Scene(sim_cfg) as scene:
        body = scene.place_upright(obj, yaw_rad, rng)
        return scan_body(scene, body, scan_cfg, rng)


def scan_scene(
    scene: Scene, c: ScanConfig, rng: np.random.Generator | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A raw scene cloud from the fixed viewpoints: every pixel that hit something (table
    and all objects), no segmentation used. Returns (points (N, 3) float32 in W, body id
    per point (N,)); the ids are ground truth for evaluation, not an input of the method.
    With ``c.depth_noise`` (the default) the sensor model applies and rng is needed."""
    K = intrinsics(c)
    clouds, ids = [], []
    for T_W_Cam in view_poses(c, scene.cfg.table_height_m):
        depth, seg = render(scene.cid, T_W_Cam, c)
        hit = depth < FAR_FRACTION * c.far_m  # pixels that hit nothing lie at the far plane
        pts, kept = sense(depth, hit, K, c, rng)
        clouds.append(pts @ T_W_Cam[:3, :3].T + T_W_Cam[:3, 3])
        ids.append(seg[kept])
    return np.concatenate(clouds).astype(np.float32), np.concatenate(ids)
