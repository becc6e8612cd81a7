"""The train stage's frame bookkeeping: D from the demonstration, grasps through inv(H)."""

from pathlib import Path

import numpy as np
import pytest

from surfgrasp.geometry.grasp import grasp_errors, rigid_part, units_to_metres
from surfgrasp.geometry.transforms import make_T, rot_z
from surfgrasp.pipeline.train import grasp_error_stats, transferred_grasps
from surfgrasp.training.sampling import stack_padded

ROOT = Path(__file__).resolve().parents[1]


def test_identity_alignment_returns_the_demonstration():
    T_O_D = np.stack([make_T(rot_z(0.3), [0.05, 0.0, 0.06])] * 2)
    out = transferred_grasps(np.stack([np.eye(4)] * 2), T_O_D, metres_per_unit=0.07)
    np.testing.assert_allclose(out, T_O_D, atol=1e-12)


def test_known_alignment_moves_the_grasp_by_its_inverse():
    """A shape whose surface sits 1 cm further along x in D needs H = T_A_D shifting by -1 cm."""
    mpu = 0.07
    H_units = make_T(np.eye(3), [-0.01 / mpu, 0.0, 0.0])
    out = transferred_grasps(H_units[None], np.eye(4)[None], mpu)
    np.testing.assert_allclose(out[0][:3, 3], [0.01, 0.0, 0.0], atol=1e-12)


def test_scale_codes_move_the_origin_but_keep_axes_orthonormal():
    T = np.diag([1.2, 0.8, 1.0, 1.0]) @ make_T(rot_z(0.2), [0.1, 0.2, 0.0])
    R = rigid_part(T)[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(units_to_metres(T, 0.5)[:3, 3], T[:3, 3] * 0.5)


def test_grasp_errors_respect_the_hand_symmetry():
    T = make_T(rot_z(0.4), [0.0, 0.0, 0.1])
    flipped = T @ np.diag([-1.0, -1.0, 1.0, 1.0])
    assert grasp_errors(flipped, T) == pytest.approx((0.0, 0.0), abs=1e-7)
    assert grasp_errors(flipped, T, symmetric=False)[1] == pytest.approx(np.pi)


def test_error_stats_skip_the_anchor_and_use_cm_and_degrees():
    truth = np.stack([np.eye(4)] * 3)
    est = truth.copy()
    est[0, 0, 3] = 1.0  # the anchor's own error is not a transfer error
    est[1, 0, 3], est[2, 0, 3] = 0.01, 0.03
    stats = grasp_error_stats(est, truth)
    assert stats["grasp_pos_err_median_cm"] == pytest.approx(2.0)
    assert stats["grasp_rot_err_median_deg"] == pytest.approx(0.0, abs=1e-6)


def test_padding_marks_missing_samples_invalid():
    a = (np.zeros((3, 3), np.float32), np.zeros(3, np.float32), np.array([True, False, False]))
    b = (np.ones((1, 3), np.float32), np.ones(1, np.float32), np.array([False]))
    data = stack_padded([a, b])
    assert data.points.shape == (2, 3, 3)
    assert data.valid.tolist() == [[True, True, True], [True, False, False]]


def _upright_cloud(rng, n=4000, radius=0.04, height=0.1):
    """Points of a cylinder wall standing on z = 0 around the origin (metres)."""
    phi, z = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, height, n)
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi), z])


def test_size_placement_carries_the_demo_to_an_object_twice_the_anchors_size():
    """Known answer: the demo frame's offset from the centroid and height above the bottom
    double on a copy twice the anchor's size, wherever that copy stands; its rotation stays
    and its size is 2. The anchor keeps the demo frame and size 1."""
    from surfgrasp.pipeline.train import size_placements
    from surfgrasp.transfer.cloud import cloud_features

    anchor = _upright_cloud(np.random.default_rng(0))
    big = 2.0 * anchor + [0.1, -0.2, 0.03]
    T_demo = make_T(rot_z(0.3), [0.06, 0.01, 0.05])
    T, size = size_placements(T_demo, [cloud_features(anchor), cloud_features(big)])
    assert np.allclose(T[0], T_demo) and size[0] == pytest.approx(1.0)
    assert size[1] == pytest.approx(2.0, rel=1e-6)
    assert np.allclose(T[1][:3, :3], T_demo[:3, :3])
    assert np.allclose(T[1][:3, 3], [0.1 + 0.12, -0.2 + 0.02, 0.03 + 0.10], atol=1e-4)


def _write_object(ws, name, family, points, sdf, surface_points, T_grasp):
    from surfgrasp import io
    from surfgrasp.artifacts import GraspSpec, SdfSamples, save_samples

    ws.object_dir(name).mkdir(parents=True)
    io.write_json(ws.meta_file(name), {"grasps": {"handle": GraspSpec(T_grasp, 0.03).to_json()}})
    ws.sdf_file(name).parent.mkdir(parents=True, exist_ok=True)
    f32 = np.float32
    save_samples(
        ws.sdf_file(name),
        SdfSamples(
            points.astype(f32),
            sdf.astype(f32),
            surface_points.astype(f32),
            np.zeros_like(surface_points, f32),
            np.zeros(3, f32),
            np.asarray(1.0, f32),
        ),
    )
    return {"name": name, "family": family, "split": "train"}


def test_a_copy_twice_the_anchors_size_trains_on_the_anchors_local_surface(tmp_path):
    """With place_by_size, a copy of the anchor scaled by 2 keeps twice the anchor's kept
    samples (the sphere scaled alike), and its starting scale code 1/2 maps them onto the
    anchor's own samples in A, with the SDF corrected to the anchor's; without it, the copy is
    cropped at the anchor's D, which lies inside the copy's wall."""
    import dataclasses

    import torch

    from surfgrasp.artifacts import Workspace, write_index
    from surfgrasp.config.compose import load_params
    from surfgrasp.geometry.se3 import transform_points
    from surfgrasp.models.local_surface import LatentCodes, sdf_unit_factor
    from surfgrasp.pipeline.train import build_training_set

    rng = np.random.default_rng(1)
    ws = Workspace(tmp_path)
    surf = _upright_cloud(rng)
    pts = surf + rng.normal(0, 0.01, surf.shape)
    sdf = np.hypot(pts[:, 0], pts[:, 1]) - 0.04  # the wall's signed distance (no caps)
    T = make_T(np.eye(3), [0.04, 0.0, 0.05])
    entries = [
        _write_object(ws, "mug_train_000", "mug", pts, sdf, surf, T),
        _write_object(ws, "pitcher_train_000", "pitcher", 2 * pts, 2 * sdf, 2 * surf, T),
    ]
    write_index(ws.meshes_dir, entries)
    spec = load_params(ROOT / "params.yaml").train.surfaces.handle
    spec = dataclasses.replace(spec, families=["mug", "pitcher"], anchor="mug_train_000", place_by_size=True)
    tset = build_training_set(ws, "handle", spec, seed=0)
    assert tset.size == pytest.approx([1.0, 2.0], rel=1e-3)
    assert np.allclose(tset.T_O_D[1][:3, 3], [0.08, 0.0, 0.10], atol=2e-3)
    d = tset.data_m
    a = d.points[0][d.valid[0]].numpy()
    b = d.points[1][d.valid[1]].numpy()
    assert len(a) == len(b) > 100
    codes = LatentCodes(2, 4, init_scale=torch.as_tensor(1.0 / tset.size, dtype=torch.float32))
    _, scale = codes.refine.effective(torch.tensor([1]))
    with torch.no_grad():
        b_A = transform_points(codes.refine.H(torch.tensor([1])), torch.as_tensor(b)[None])[0].numpy()
    assert np.allclose(b_A, a, atol=1e-6)  # the same samples, kept in the same order
    sdf_b = (d.sdf[1][d.valid[1]] * sdf_unit_factor(scale)[0]).detach().numpy()  # pred / factor = target
    assert np.allclose(sdf_b, d.sdf[0][d.valid[0]].numpy(), atol=1e-6)

    off = build_training_set(ws, "handle", dataclasses.replace(spec, place_by_size=False), seed=0)
    assert np.allclose(off.size, 1.0) and np.allclose(off.T_O_D[1], T)


def test_initial_scale_codes_must_be_one_positive_value_per_shape():
    import torch

    from surfgrasp.models.local_surface import LatentCodes

    codes = LatentCodes(3, 4, anchor=0, init_scale=torch.tensor([1.0, 0.5, 2.0]))
    assert codes.refine.effective()[1].tolist() == [[1.0] * 3, [0.5] * 3, [2.0] * 3]
    with pytest.raises(ValueError, match="init_scale must be 3 finite values > 0"):
        LatentCodes(3, 4, init_scale=torch.tensor([1.0, 0.0, 2.0]))
