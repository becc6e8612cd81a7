"""NOCS baseline (docs/baselines.md) on synthetic boxes with hand-computed answers."""

import numpy as np
import pytest

from surfgrasp import io
from surfgrasp.artifacts import Workspace
from surfgrasp.geometry.grasp import grasp_errors
from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.objects.grasps import grasp_frame
from surfgrasp.transfer.baselines import (
    NocsRepresentative,
    load_representative,
    representative_name,
    scaled_rotation,
    transfer_nocs,
    unit_box,
)


def box_points(a: float, b: float, h: float, n: int = 4000, seed: int = 0) -> np.ndarray:
    """Surface points of an a x b x h box in its canonical frame O (footprint centre at the
    origin, bottom at z = 0), its 8 corners included so the box of the points is exact."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-a / 2, -b / 2, 0.0]), np.array([a / 2, b / 2, h])
    p = rng.uniform(lo, hi, (n, 3))
    axis = rng.integers(0, 3, n)
    side = rng.integers(0, 2, n).astype(bool)
    p[np.arange(n), axis] = np.where(side, hi[axis], lo[axis])
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    return np.concatenate([p, corners])


def side_grasp_O(a: float, h: float) -> np.ndarray:
    """At the centre of the +x face, approaching toward -x, closing along y."""
    return grasp_frame((a / 2, 0.0, h / 2), (-1, 0, 0), (0, 1, 0))


def representative(
    a: float, b: float, h: float, T_O_G: np.ndarray, opening: float = 0.04
) -> NocsRepresentative:
    lo, size = unit_box(box_points(a, b, h))
    return NocsRepresentative("rep", "cylinder", T_O_G, opening, lo, size)


def place(T_W_O: np.ndarray, pts_O: np.ndarray) -> np.ndarray:
    return pts_O @ T_W_O[:3, :3].T + T_W_O[:3, 3]


def test_zero_error_returns_the_objects_grasp_on_a_differently_sized_box():
    # Representative 16 x 8 x 12 cm; test box 20 x 10 x 10 cm at yaw 37 deg: the same NOCS
    # point (1, 0.5, 0.5) of both is the centre of their +x face.
    rep = representative(0.16, 0.08, 0.12, side_grasp_O(0.16, 0.12))
    T_W_O = yaw_T(np.radians(37.0))
    T_W_O[:3, 3] = [0.3, -0.1, 0.02]
    res = transfer_nocs(rep, place(T_W_O, box_points(0.2, 0.1, 0.1, seed=1)), np.radians(37.0), 0.0, 0.08)
    pos, rot = grasp_errors(res.T_world_grasp, T_W_O @ side_grasp_O(0.2, 0.1), symmetric=False)
    assert pos < 1e-9 and rot < 1e-9
    # The closing axis is y: the opening scales with the boxes' depth ratio, 10 / 8.
    assert res.opening_m == pytest.approx(0.04 * 0.1 / 0.08)
    assert res.method == "nocs_0deg" and res.extra["representative"] == "rep"


def test_40_deg_error_gives_the_hand_computed_offset():
    a, b, h = 0.2, 0.1, 0.1
    rep = representative(a, b, h, side_grasp_O(a, h))
    cloud = box_points(a, b, h, seed=2)  # true yaw 0, at the origin of W
    res = transfer_nocs(rep, cloud, 0.0, 40.0, 0.08)
    # In the frame turned by 40 deg the box is turned by -40 deg: its box half-width along
    # x is hx = a/2 cos 40 + b/2 sin 40 = 0.10874 m. NOCS x = 1, y = 0.5 put the grasp at
    # (hx, 0, h/2) of that frame, i.e. (hx cos 40, hx sin 40, h/2) = (0.0833, 0.0699, 0.05)
    # in W, against the expert's (a/2, 0, h/2): 7.19 cm away, turned by 40 deg.
    c, s = np.cos(np.radians(40.0)), np.sin(np.radians(40.0))
    hx = a / 2 * c + b / 2 * s
    np.testing.assert_allclose(res.T_world_grasp[:3, 3], [hx * c, hx * s, h / 2], atol=1e-12)
    pos, rot = grasp_errors(res.T_world_grasp, side_grasp_O(a, h), symmetric=False)
    assert pos == pytest.approx(np.hypot(hx * c - a / 2, hx * s), abs=1e-12)
    assert pos == pytest.approx(0.07187, abs=1e-5)
    assert np.degrees(rot) == pytest.approx(40.0, abs=1e-9)
    # The closing axis stays along the turned frame's y, so the opening follows that
    # frame's box depth hy = a/2 sin 40 + b/2 cos 40 relative to b/2.
    assert res.opening_m == pytest.approx(0.04 * (a / 2 * s + b / 2 * c) / (b / 2))


def test_the_result_moves_with_the_cloud():
    # The turn is about the box centre, but any pivot gives the same grasp: min/max
    # normalisation removes translation, so moving the cloud moves the grasp with it.
    rep = representative(0.2, 0.1, 0.1, side_grasp_O(0.2, 0.1))
    cloud = box_points(0.2, 0.1, 0.1, seed=3)
    t = np.array([0.4, -0.7, 0.1])
    a = transfer_nocs(rep, cloud, 0.0, 40.0, 0.08).T_world_grasp
    b = transfer_nocs(rep, cloud + t, 0.0, 40.0, 0.08).T_world_grasp
    np.testing.assert_allclose(b[:3, 3], a[:3, 3] + t, atol=1e-12)
    np.testing.assert_allclose(b[:3, :3], a[:3, :3], atol=1e-12)


def test_scaled_rotation_keeps_aligned_axes_and_follows_a_sloped_wall():
    R = side_grasp_O(0.2, 0.1)[:3, :3]
    np.testing.assert_allclose(scaled_rotation(R, [1.7, 0.6, 1.2]), R, atol=1e-12)
    # A rim grasp approaching down a wall of slope dr/dz = 0.5 (approach (0.5, 0, -1)):
    # twice as wide in x, the scaled wall has slope 1, the approach is (1, 0, -1)/sqrt 2.
    R = grasp_frame((0, 0, 0), (0.5, 0, -1), (1, 0, 0.5))[:3, :3]
    Rs = scaled_rotation(R, [2.0, 1.0, 1.0])
    np.testing.assert_allclose(Rs[:, 2], np.array([1.0, 0, -1]) / np.sqrt(2), atol=1e-12)
    np.testing.assert_allclose(Rs.T @ Rs, np.eye(3), atol=1e-12)
    assert np.linalg.det(Rs) == pytest.approx(1.0)
    assert abs(Rs[:, 1] @ Rs[:, 2]) < 1e-12  # the pads (normal y) stay parallel to the wall


def test_flat_cloud_is_rejected_with_the_axis():
    pts = np.random.default_rng(0).uniform(0, 1, (50, 3))
    pts[:, 2] = 0.0
    with pytest.raises(ValueError, match="flat along axis 2"):
        unit_box(pts)


def test_representative_is_the_first_val_object_of_the_family():
    index = [
        {"name": "mug_val_001", "family": "mug", "split": "val", "grasps": ["handle", "rim"]},
        {"name": "mug_val_000", "family": "mug", "split": "val", "grasps": ["handle", "rim"]},
        {"name": "mug_train_000", "family": "mug", "split": "train", "grasps": ["handle", "rim"]},
        {"name": "bowl_test_000", "family": "bowl", "split": "test", "grasps": ["rim"]},
    ]
    assert representative_name(index, "mug", "handle", "val") == "mug_val_000"
    with pytest.raises(ValueError, match="no 'val' object of family 'bowl'"):
        representative_name(index, "bowl", "rim", "val")


def test_representatives_skip_families_without_objects_and_need_one_where_there_are(monkeypatch):
    """A row family configured with no objects at all (counts 0) needs no representative; one
    with test objects but no val object is an error naming the family."""
    from surfgrasp.transfer import baselines
    from surfgrasp.transfer.config import RowSpec, TransferConfig

    monkeypatch.setattr(baselines, "load_representative", lambda ws, name, surface, points, seed: name)
    rows = {
        "mugs-handle": RowSpec(families=["mug"], surface="handle"),
        "mugs-rim": RowSpec(families=["mug"], surface="rim"),
        "cups-handle": RowSpec(families=["cup"], surface="handle"),
    }
    index = [
        {"name": "mug_val_000", "family": "mug", "split": "val", "grasps": ["handle", "rim"]},
        {"name": "mug_test_000", "family": "mug", "split": "test", "grasps": ["handle", "rim"]},
    ]
    reps = baselines.nocs_representatives(None, index, TransferConfig(seed=0, rows=rows))
    assert reps == {("mug", "handle"): "mug_val_000", ("mug", "rim"): "mug_val_000"}
    index.append({"name": "cup_test_000", "family": "cup", "split": "test", "grasps": ["handle", "rim"]})
    with pytest.raises(ValueError, match="no 'val' object of family 'cup'"):
        baselines.nocs_representatives(None, index, TransferConfig(seed=0, rows=rows))


def test_load_representative_samples_its_mesh_in_its_frame(tmp_path):
    import trimesh

    ws = Workspace(tmp_path)
    ws.object_dir("box_val_000").mkdir(parents=True)
    mesh = trimesh.creation.box([0.2, 0.1, 0.1])
    mesh.apply_translation([0, 0, 0.05])
    mesh.export(ws.mesh_file("box_val_000"))
    T = side_grasp_O(0.2, 0.1)
    grasps = {"cylinder": {"T_obj_grasp": T.tolist(), "opening_m": 0.11}}
    io.write_json(ws.meta_file("box_val_000"), {"grasps": grasps})
    rep = load_representative(ws, "box_val_000", "cylinder", 5000, seed=0)
    np.testing.assert_allclose(rep.lo, [-0.1, -0.05, 0.0], atol=3e-3)
    np.testing.assert_allclose(rep.size, [0.2, 0.1, 0.1], atol=6e-3)
    np.testing.assert_allclose(rep.grasp_nocs, [1.0, 0.5, 0.5], atol=0.03)
    assert rep.name == "box_val_000" and rep.opening_m == 0.11
    with pytest.raises(ValueError, match="no 'handle' grasp"):
        load_representative(ws, "box_val_000", "handle", 100, seed=0)
