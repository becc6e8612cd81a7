"""Scanning camera: extrinsics round trip, the RGB-D sensor model, and a known box scanned
from the fixed views, segmented from the scene or by the simulator's mask."""

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from surfgrasp.perception.config import SceneConfig
from surfgrasp.sim.camera import (
    T_CAM_GL,
    ScanSegmentationError,
    axial_std,
    backproject,
    clean_cloud,
    depth_edges,
    gl_view_matrix,
    intrinsics,
    quantise_depth,
    render,
    scan_object,
    sense,
    view_poses,
)
from surfgrasp.sim.config import ScanConfig, Segmentation, SimConfig
from surfgrasp.sim.poses import inv
from surfgrasp.sim.primitives import box_object
from surfgrasp.sim.scene import Scene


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
@pytest.mark.parametrize("segmentation,depth_noise", [("mask", False), ("mask", True), ("scene", True)])
def test_box_scan_lies_on_the_box_faces(segmentation, depth_noise):
    box = box_object((0.06, 0.08, 0.10))
    sim_cfg = SimConfig(table_height_m=0.3)
    cfg = ScanConfig(segmentation=segmentation, depth_noise=depth_noise)
    scan = scan_object(box, yaw_rad=0.4, sim_cfg=sim_cfg, scan_cfg=cfg, seed=3)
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
def test_scan_is_deterministic_per_seed():
    """The default scan (sensor noise, scene segmentation): same seed, same cloud."""
    box = box_object()
    a = scan_object(box, 0.2, scan_cfg=ScanConfig(), seed=1)
    b = scan_object(box, 0.2, scan_cfg=ScanConfig(), seed=1)
    c = scan_object(box, 0.2, scan_cfg=ScanConfig(), seed=2)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.points.shape != c.points.shape or not np.array_equal(a.points, c.points)


# -- the RGB-D sensor model (no simulator) -------------------------------------------------
def _plane(z: float, cfg: ScanConfig) -> np.ndarray:
    return np.full((cfg.height_px, cfg.width_px), z)


def _all(depth: np.ndarray) -> np.ndarray:
    return np.ones_like(depth, dtype=bool)


def test_the_defaults_are_the_published_constants():
    c = ScanConfig()
    assert c.depth_noise and c.segmentation == Segmentation.scene == "scene"
    assert (c.axial_std_m, c.axial_std_quad_per_m, c.axial_std_z0_m) == (0.0012, 0.0019, 0.4)
    assert c.lateral_std_per_m == pytest.approx(0.8 / 585)
    assert c.quant_step_per_m == 0.00285 and c.edge_jump_m == 0.02 and c.edge_dropout == 0.5
    assert c.sensor_focal_px == 585.0
    assert c.segment == SceneConfig()


@pytest.mark.parametrize("z", [0.5, 1.5])
def test_axial_and_lateral_noise_std_grow_with_depth_as_published(z):
    """A fronto-parallel plane at depth z (quantisation off): the std of the depth is
    a + b (z - z0)^2, that of the lateral offset k z (Nguyen et al. 2012)."""
    cfg = ScanConfig(quant_step_per_m=0.0)
    K = intrinsics(cfg)
    depth = _plane(z, cfg)
    pts, kept = sense(depth, _all(depth), K, cfg, np.random.default_rng(0))
    assert kept.all()  # a flat plane has no depth edge
    expected = 0.0012 + 0.0019 * (z - 0.4) ** 2
    assert axial_std(np.array(z), cfg) == pytest.approx(expected)
    assert np.std(pts[:, 2]) == pytest.approx(expected, rel=0.05)
    # The lateral offset: the point minus the exact back-projection of its pixel at its depth.
    v, u = np.nonzero(kept)
    dx = pts[:, 0] - (u + 0.5 - K[0, 2]) * pts[:, 2] / K[0, 0]
    dy = pts[:, 1] - (v + 0.5 - K[1, 2]) * pts[:, 2] / K[1, 1]
    assert np.std(dx) == pytest.approx(0.8 / 585 * z, rel=0.05)
    assert np.std(dy) == pytest.approx(0.8 / 585 * z, rel=0.05)
    assert abs(np.mean(dx)) < 0.1 * 0.8 / 585 * z


def test_depth_is_quantised_on_the_disparity_grid():
    """Depths lie on z = 1 / (c m), m whole, whose step is c z^2 (2.85 mm at 1 m)."""
    cfg = ScanConfig()
    c = cfg.quant_step_per_m
    depth = _plane(1.0, cfg)
    pts, _ = sense(depth, _all(depth), intrinsics(cfg), cfg, np.random.default_rng(0))
    m = 1.0 / (c * pts[:, 2])
    np.testing.assert_allclose(m, np.rint(m), atol=1e-6)
    levels = np.unique(pts[:, 2])
    assert len(levels) >= 3  # the noise spreads the plane over several steps
    near = levels[np.abs(levels - 1.0) < 0.01]
    np.testing.assert_allclose(np.diff(near), c * near[:-1] ** 2, rtol=0.02)
    steps = np.diff(np.unique(quantise_depth(np.linspace(0.495, 0.505, 2001), cfg)))
    np.testing.assert_allclose(steps, c * 0.5**2, rtol=0.02)


def test_pixels_at_a_depth_step_drop_out_and_a_flat_area_keeps_all():
    cfg = ScanConfig()
    depth = _plane(0.5, cfg)
    depth[:, cfg.width_px // 2 :] = 0.6  # a 10 cm step between two columns
    edge = depth_edges(depth, cfg)
    assert edge.sum(axis=0).nonzero()[0].tolist() == [cfg.width_px // 2 - 1, cfg.width_px // 2]
    _, kept = sense(depth, _all(depth), intrinsics(cfg), cfg, np.random.default_rng(0))
    assert kept[~edge].all()
    # a render pixel at an edge drops with edge_dropout x f / sensor_focal_px: the sensor's band
    # is one of its own pixels, a quarter of a 160 x 120 render pixel (f 145 px against 585)
    f = intrinsics(cfg)[0, 0]
    share = cfg.edge_dropout * f / cfg.sensor_focal_px
    assert 0.08 < share < 0.15
    assert abs((1 - kept[edge].mean()) - share) < 0.06  # 240 edge pixels
    sensor_sized = replace(cfg, sensor_focal_px=f)  # a render at the sensor's own resolution
    _, kept = sense(depth, _all(depth), intrinsics(cfg), sensor_sized, np.random.default_rng(0))
    assert 0.4 < kept[edge].mean() < 0.6  # edge_dropout 0.5 of its pixels
    always = replace(sensor_sized, edge_dropout=1.0)
    _, kept = sense(depth, _all(depth), intrinsics(cfg), always, np.random.default_rng(0))
    assert not kept[edge].any()
    # A slope whose 3x3 neighbourhoods span 10 mm (< edge_jump_m) is no edge.
    slope = 0.5 + 0.005 * np.arange(cfg.width_px)[None, :] + 0 * depth
    assert not depth_edges(slope, cfg).any()


def test_sensor_noise_is_seeded():
    cfg = ScanConfig()
    depth = _plane(0.7, cfg)
    depth[:40] = 0.9
    a, ka = sense(depth, _all(depth), intrinsics(cfg), cfg, np.random.default_rng(5))
    b, kb = sense(depth, _all(depth), intrinsics(cfg), cfg, np.random.default_rng(5))
    c, _ = sense(depth, _all(depth), intrinsics(cfg), cfg, np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ka, kb)
    assert a.shape != c.shape or not np.array_equal(a, c)
    with pytest.raises(ValueError, match="seeded numpy Generator"):
        sense(depth, _all(depth), intrinsics(cfg), cfg, None)


def test_no_noise_is_the_exact_back_projection():
    cfg = ScanConfig(depth_noise=False)
    depth = _plane(0.7, cfg)
    depth[:40] = 0.9
    pts, kept = sense(depth, _all(depth), intrinsics(cfg), cfg, None)
    np.testing.assert_array_equal(pts, backproject(depth, _all(depth), intrinsics(cfg)))
    assert kept.all()


def test_a_bad_segmentation_is_one_line_naming_field_value_and_choices(root):
    from surfgrasp.config.compose import ConfigError, compose_config

    with pytest.raises(ValueError) as err:
        ScanConfig(segmentation="masks")
    assert str(err.value) == "sim.scan.segmentation = 'masks': must be one of scene, mask"
    with pytest.raises(ConfigError) as err:
        compose_config(["sim.scan.segmentation=masks"], root / "conf")
    assert "\n" not in str(err.value) and str(err.value).endswith(
        "bad value for 'sim.scan.segmentation': Invalid value 'masks', expected one of [scene, mask]"
    )


# -- scene segmentation against the mask (PyBullet) ----------------------------------------
@pytest.mark.sim
def test_a_box_segmented_from_the_scene_has_no_table_points_and_the_mask_extent():
    """No mask: the box's cloud out of the cloud of every pixel holds no table point (none
    at or below the table, the lowest ones on the box's sides) and spans the mask scan's box."""
    box = box_object((0.06, 0.08, 0.10))
    sim_cfg = SimConfig(table_height_m=0.3)
    scene = scan_object(box, 0.4, sim_cfg, ScanConfig(segmentation="scene"), seed=3)
    mask = scan_object(box, 0.4, sim_cfg, ScanConfig(segmentation="mask"), seed=3)
    np.testing.assert_array_equal(scene.T_W_O, mask.T_W_O)
    T = scene.T_W_O
    P_O = (scene.points - T[:3, 3]) @ T[:3, :3]
    M_O = (mask.points - T[:3, 3]) @ T[:3, :3]
    assert scene.points[:, 2].min() > 0.3 + 0.001  # the table top is z = 0.3: nothing on it
    low = P_O[:, 2] < 0.006  # the base band: points there hug the box's sides
    assert np.all(np.abs(P_O[low, 0]) < 0.03 + 0.004) and np.all(np.abs(P_O[low, 1]) < 0.04 + 0.004)
    dist = np.abs(trimesh.proximity.signed_distance(box.mesh, P_O))
    assert dist.max() < 0.008
    np.testing.assert_allclose(P_O.min(axis=0), M_O.min(axis=0), atol=0.003)
    np.testing.assert_allclose(P_O.max(axis=0), M_O.max(axis=0), atol=0.003)
    assert 0.8 < len(scene.points) / len(mask.points) < 1.05


@pytest.mark.sim
def test_the_noiseless_mask_scan_is_the_old_scan():
    """segmentation=mask, depth_noise=false: the body's mask pixels back-projected exactly,
    merged and cleaned, as before the sensor model."""
    box = box_object((0.06, 0.08, 0.10))
    sim_cfg, cfg = SimConfig(table_height_m=0.3), ScanConfig(segmentation="mask", depth_noise=False)
    scan = scan_object(box, 0.4, sim_cfg, cfg, seed=3)
    K = intrinsics(cfg)
    with Scene(sim_cfg) as scene:
        body = scene.place_upright(box, 0.4, np.random.default_rng(3))
        clouds = []
        for T_W_Cam in view_poses(cfg, sim_cfg.table_height_m):
            depth, seg = render(scene.cid, T_W_Cam, cfg)
            clouds.append(backproject(depth, seg == body, K) @ T_W_Cam[:3, :3].T + T_W_Cam[:3, 3])
        np.testing.assert_array_equal(scan.T_W_O, scene.pose(body))
    np.testing.assert_array_equal(scan.points, clean_cloud(np.concatenate(clouds), cfg))


@pytest.mark.sim
def test_no_object_found_raises_with_the_empty_scan_and_nothing_seen_is_an_empty_cloud():
    box = box_object()
    cfg = ScanConfig(segment=SceneConfig(min_object_points=100_000))
    with pytest.raises(ScanSegmentationError, match=r"sim.scan.segment.*at least 100000") as err:
        scan_object(box, 0.0, scan_cfg=cfg, seed=0)
    assert err.value.scan.points.shape == (0, 3) and err.value.scan.T_W_O.shape == (4, 4)
    assert len(err.value.scan.T_W_Cam) == cfg.num_views + 1
    blind = scan_object(box, 0.0, scan_cfg=ScanConfig(far_m=0.1), seed=0)  # the far plane before all
    assert blind.points.shape == (0, 3)
