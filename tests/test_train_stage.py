"""The train stage's frame bookkeeping: D from the demonstration, grasps through inv(H)."""

import numpy as np
import pytest

from surfgrasp.geometry.grasp import grasp_errors, rigid_part, units_to_metres
from surfgrasp.geometry.transforms import make_T, rot_z
from surfgrasp.pipeline.train import grasp_error_stats, transferred_grasps
from surfgrasp.training.sampling import stack_padded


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
