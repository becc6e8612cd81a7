"""Scanning camera: extrinsics round trip and a known box scanned from the fixed views."""

import numpy as np
import pytest
import trimesh

from surfgrasp.sim.camera import T_CAM_GL, backproject, gl_view_matrix, intrinsics, scan_object, view_poses
from surfgrasp.sim.config import ScanConfig, SimConfig
from surfgrasp.sim.poses import inv
from surfgrasp.sim.primitives import box_object


@pytest.mark.parametrize("top_view", [True, False])
def test_view_poses_are_rigid_and_look_at_target(top_view):
    cfg = ScanConfig(top_view=top_view)
    poses = view_poses(cfg, table_height_m=0.2)
    assert len(poses) == cfg.num_views + int(top_view)
    target = np.array([0, 0, 0.2 + cfg.look_at_height_m])
    for T in poses:
        R = T[:3, :3]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        # The target lies on the optical axis (+z of Cam) in front of the camera.
        t_cam = inv(T) @ np.append(target, 1)
        np.testing.assert_allclose(t_cam[:2], 0, atol=1e-12)
        assert t_cam[2] > 0


def test_extrinsics_round_trip_through_gl_view_matrix():
    T_W_Cam = view_poses(ScanConfig(), 0.0)[1]
    V = np.array(gl_view_matrix(T_W_Cam)).reshape(4, 4).T  # column-major -> matrix
    np.testing.assert_allclose(inv(V) @ inv(T_CAM_GL), T_W_Cam, atol=1e-12)


def test_backproject_inverts_pinhole_projection():
    cfg = ScanConfig()
    K = intrinsics(cfg)
    depth = np.full((cfg.height_px, cfg.width_px), 0.5)
    mask = np.zeros_like(depth, dtype=bool)
    mask[10, 20] = True
    pt = backproject(depth, mask, K)[0]
    uvw = K @ pt
    np.testing.assert_allclose(uvw[:2] / uvw[2], [20.5, 10.5])
    assert pt[2] == pytest.approx(0.5)


@pytest.mark.sim
@pytest.mark.parametrize("noise", [0.0, 0.002])
def test_box_scan_lies_on_the_box_faces(noise):
    box = box_object((0.06, 0.08, 0.10))
    sim_cfg = SimConfig(table_height_m=0.3)
    scan = scan_object(box, yaw_rad=0.4, sim_cfg=sim_cfg, scan_cfg=ScanConfig(noise_std_m=noise), seed=3)
    assert scan.points.dtype == np.float32 and scan.points.shape[1] == 3
    assert len(scan.points) > 500
    T = scan.T_W_O
    assert T[2, 3] == pytest.approx(0.3, abs=2e-3)
    P_O = (scan.points - T[:3, 3]) @ T[:3, :3]
    dist = np.abs(trimesh.proximity.signed_distance(box.mesh, P_O))
    assert np.percentile(dist, 95) < 0.004 and dist.max() < 0.008
    # No table points: nothing below the box bottom, and the top face is seen.
    assert P_O[:, 2].min() > -0.002
    assert (P_O[:, 2] > 0.098).sum() > 50
    assert scan.K.shape == (len(scan.T_W_Cam), 3, 3)


@pytest.mark.sim
def test_scan_is_deterministic():
    box = box_object()
    cfg = ScanConfig(noise_std_m=0.002)
    a = scan_object(box, 0.2, scan_cfg=cfg, seed=1)
    b = scan_object(box, 0.2, scan_cfg=cfg, seed=1)
    np.testing.assert_array_equal(a.points, b.points)
