"""Scene segmentation on synthetic clouds: table plane, clusters, the chosen object, the
plane frame, depth back-projection and input errors."""

import json

import numpy as np
import pytest
from PIL import Image

from surfgrasp.perception.scene import (
    SceneConfig,
    SceneError,
    depth_to_points,
    parse_near,
    scene_object_from_files,
    segment_scene,
)


def _tilt(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def _box_points(rng, centre, size, n):
    """Points on the visible faces (top and sides) of an axis-aligned box standing on z=0."""
    pts = rng.uniform(-0.5, 0.5, (n, 3)) * size
    face = rng.integers(0, 5, n)
    for axis, sign, k in ((0, 1, 0), (0, -1, 1), (1, 1, 2), (1, -1, 3)):
        pts[face == k, axis] = sign * size[axis] / 2
    pts[face == 4, 2] = size[2] / 2
    return pts + np.array([centre[0], centre[1], size[2] / 2])


def _scene(rng, tilt_deg=0.0, noise=0.001):
    table = np.column_stack([rng.uniform(-0.4, 0.4, (20000, 2)), np.zeros(20000)])
    objs = {
        "big": _box_points(rng, (0.15, 0.0), np.array([0.08, 0.08, 0.12]), 6000),
        "mid": _box_points(rng, (-0.1, 0.1), np.array([0.06, 0.06, 0.08]), 3000),
        "small": _box_points(rng, (-0.1, -0.15), np.array([0.04, 0.04, 0.05]), 1500),
    }
    pts = np.vstack([table, *objs.values()]) + rng.normal(0, noise, (20000 + 10500, 3))
    R = _tilt(tilt_deg)
    return pts @ R.T + [0, 0, 0.7], objs, R


@pytest.mark.parametrize("tilt_deg", [0.0, 12.0])
def test_largest_or_nearest_object_in_the_plane_frame(tilt_deg):
    pts, _objs, R = _scene(np.random.default_rng(0), tilt_deg)
    seg = segment_scene(pts, SceneConfig())
    assert len(seg.cluster_sizes) == 3 and seg.chosen == 0
    assert np.allclose(seg.plane_W[:3], R[:, 2], atol=0.01)  # the up normal of the tilted table
    top = seg.points_P[:, 2].max()
    assert abs(top - 0.12) < 0.006 and seg.points_P[:, 2].min() < 0.004  # base taken back
    assert np.allclose(seg.T_W_P[:3, 2], seg.plane_W[:3])
    near = R @ np.array([-0.1, -0.15, 0.02]) + [0, 0, 0.7]
    small = segment_scene(pts, SceneConfig(), near_W=near)
    assert small.chosen == 2 and abs(small.points_P[:, 2].max() - 0.05) < 0.006
    centre_P = np.linalg.inv(small.T_W_P) @ np.append(near, 1.0)
    assert np.linalg.norm(centre_P[:2]) < 0.01  # P's origin lies below the chosen object
    assert np.allclose(small.to_world(np.eye(4))[:3, 3], small.T_W_P[:3, 3])


def test_steep_plane_empty_table_and_bad_points_are_rejected():
    pts, _, _ = _scene(np.random.default_rng(1), tilt_deg=60.0)
    with pytest.raises(SceneError, match="tilted 60.*at most 30"):
        segment_scene(pts, SceneConfig())
    rng = np.random.default_rng(2)
    table = np.column_stack([rng.uniform(-0.4, 0.4, (5000, 2)), rng.normal(0, 0.0005, 5000)])
    with pytest.raises(SceneError, match="above the table plane"):
        segment_scene(table, SceneConfig())
    with pytest.raises(SceneError, match=r"shape \(4, 2\)"):
        segment_scene(np.zeros((4, 2)), SceneConfig())


def test_depth_back_projection_matches_the_pinhole_model():
    K = np.array([[100.0, 0, 32], [0, 100.0, 24], [0, 0, 1]])
    depth = np.full((48, 64), 0.5)
    depth[0, 0] = 0.0  # invalid pixel
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.2, 0.3]
    pts = depth_to_points(depth, K, T)
    assert len(pts) == 48 * 64 - 1
    pixel = pts[24 * 64 + 32 - 1]  # (u, v) = (32, 24), row-major after the skipped (0, 0)
    assert np.allclose(pixel, [0.1 + 0.5 * 0.5 / 100, 0.2 + 0.5 * 0.5 / 100, 0.8])  # centre at +0.5 px


def test_depth_files_round_trip_and_errors(tmp_path):
    depth = np.full((40, 60), 500, dtype=np.uint16)  # 0.5 m in millimetres
    Image.fromarray(depth).save(tmp_path / "d.png")
    (tmp_path / "K.json").write_text(json.dumps({"fx": 80, "fy": 80, "cx": 30, "cy": 20}))
    (tmp_path / "T.json").write_text(json.dumps({"T_world_camera": np.eye(4).tolist()}))
    with pytest.raises(SceneError, match="above the table|plane"):  # a wall of constant depth: no object
        scene_object_from_files(
            depth=tmp_path / "d.png", intrinsics=tmp_path / "K.json", T_world_camera=tmp_path / "T.json"
        )
    (tmp_path / "bad.json").write_text(json.dumps({"fx": 80}))
    with pytest.raises(SceneError, match="bad.json: intrinsics need numbers fx, fy, cx, cy"):
        scene_object_from_files(depth=tmp_path / "d.png", intrinsics=tmp_path / "bad.json")
    (tmp_path / "skew.json").write_text(json.dumps((2 * np.eye(4)).tolist()))
    with pytest.raises(SceneError, match="skew.json: T_world_camera is not a rigid"):
        scene_object_from_files(
            depth=tmp_path / "d.png", intrinsics=tmp_path / "K.json", T_world_camera=tmp_path / "skew.json"
        )
    with pytest.raises(SceneError, match="needs intrinsics"):
        scene_object_from_files(depth=tmp_path / "d.png")
    with pytest.raises(SceneError, match="not both"):
        scene_object_from_files(depth=tmp_path / "d.png", scene=tmp_path / "c.ply")
    with pytest.raises(SceneError, match="nothere.ply: no such file"):
        scene_object_from_files(scene=tmp_path / "nothere.ply")


def test_scene_cloud_file_and_near_parsing(tmp_path):
    pts, _, _ = _scene(np.random.default_rng(3))
    np.save(tmp_path / "scene.npy", pts)
    seg = scene_object_from_files(scene=tmp_path / "scene.npy", near="-0.1,0.1,0.75")
    assert seg.chosen == 1
    assert np.allclose(parse_near("1, 2,3"), [1, 2, 3])
    for bad in ("1,2", "a,b,c", "1,2,nan"):
        with pytest.raises(SceneError, match="--near.*three numbers"):
            parse_near(bad)
