"""SE(3)/SO(3) maps: round trips, group properties, singular cases, scipy agreement."""

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from surfgrasp.geometry import transforms as tf
from surfgrasp.geometry.se3 import (
    hat,
    left_jacobian,
    se3_exp,
    se3_exp_parts,
    se3_log,
    so3_exp,
    so3_log,
    transform_points,
)
from surfgrasp.geometry.transforms import invert_T, make_T, pose_error, rot_z, rotation_error, yaw_of, yaw_T


def _twists(n: int, max_angle: float, dtype=torch.float64, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    axis = torch.nn.functional.normalize(torch.randn(n, 3, generator=g, dtype=dtype), dim=-1)
    angle = torch.rand(n, 1, generator=g, dtype=dtype) * max_angle
    return torch.cat((axis * angle, torch.randn(n, 3, generator=g, dtype=dtype)), -1)


@pytest.mark.parametrize("dtype,tol", [(torch.float64, 1e-9), (torch.float32, 2e-3)])
def test_log_exp_round_trip(dtype, tol):
    xi = _twists(10_000, np.pi - 1e-3, dtype)
    assert torch.allclose(se3_log(se3_exp(xi)), xi, atol=tol)


def test_exp_log_round_trip_random_poses():
    R = torch.tensor(Rotation.random(10_000, random_state=1).as_matrix())
    T = torch.eye(4, dtype=torch.float64).repeat(10_000, 1, 1)
    T[:, :3, :3], T[:, :3, 3] = R, torch.randn(10_000, 3, dtype=torch.float64)
    assert torch.allclose(se3_exp(se3_log(T)), T, atol=1e-7)


def test_rotation_is_orthonormal():
    R = se3_exp(_twists(10_000, 3 * np.pi, torch.float32))[:, :3, :3]
    eye = torch.eye(3).expand_as(R)
    assert torch.allclose(R @ R.transpose(1, 2), eye, atol=1e-5)
    assert torch.allclose(torch.linalg.det(R), torch.ones(len(R)), atol=1e-5)


def test_matches_scipy_rotation():
    xi = _twists(1000, 3.0)
    R_ref = Rotation.from_rotvec(xi[:, :3].numpy()).as_matrix()
    assert np.allclose(so3_exp(xi[:, :3]).numpy(), R_ref, atol=1e-12)
    assert np.allclose(se3_exp(xi)[:, :3, :3].numpy(), R_ref, atol=1e-12)


def test_left_jacobian_translation_small_angle_limit():
    t = torch.tensor([[0.0, 0.0, 0.0, 1.0, 2.0, 3.0]])
    assert torch.allclose(se3_exp(t)[0, :3, 3], t[0, 3:])


@pytest.mark.parametrize("scale", [0.0, 1e-6, 1e-3, 0.2])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_values_and_gradients_finite_near_identity(scale, dtype):
    xi = (
        torch.tensor([[0.3, -0.5, 0.8, 0.1, 0.2, 0.3]], dtype=dtype)
        * torch.tensor([scale] * 3 + [1.0] * 3, dtype=dtype)
    ).requires_grad_(True)
    T = se3_exp(xi)
    (g,) = torch.autograd.grad(T.sum() + (T * T).sum(), xi)
    assert torch.isfinite(T).all() and torch.isfinite(g).all()
    R = so3_exp(xi[:, :3])
    (g2,) = torch.autograd.grad(R.sum(), xi)
    assert torch.isfinite(g2).all()


def test_gradcheck_across_taylor_switch():
    for th in (0.05, 0.1, 0.11, 1.0):
        xi = torch.tensor([[th, 0.0, 0.0, 0.3, -0.2, 0.1]], dtype=torch.float64, requires_grad=True)
        assert torch.autograd.gradcheck(se3_exp, (xi,))


def test_log_near_pi():
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    for th in (np.pi - 1e-6, np.pi - 1e-3, np.pi):
        R = torch.tensor(Rotation.from_rotvec(axis * th).as_matrix())[None]
        w = so3_log(R)[0].numpy()
        assert np.allclose(Rotation.from_rotvec(w).as_matrix(), R[0].numpy(), atol=1e-6)


@pytest.mark.parametrize("bad", [(5,), (4, 5), (4, 6, 1)])
def test_wrong_shapes_raise(bad):
    with pytest.raises(ValueError):
        se3_exp(torch.zeros(bad))


def test_transform_points_and_numpy_helpers():
    R = Rotation.from_rotvec([0.1, 0.2, 0.3]).as_matrix()
    T = make_T(R, [1.0, 2.0, 3.0])
    X = np.random.default_rng(0).normal(size=(7, 3))
    Y = transform_points(torch.tensor(T)[None], torch.tensor(X)[None])[0].numpy()
    assert np.allclose(Y, X @ R.T + T[:3, 3])
    assert np.allclose(invert_T(T) @ T, np.eye(4))
    assert pose_error(T, T) == pytest.approx((0.0, 0.0), abs=1e-7)
    assert rotation_error(yaw_T(0.3), np.eye(4)) == pytest.approx(0.3)
    assert np.allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0])


def test_numpy_transform_points_matches_torch_and_inverts():
    R = Rotation.from_rotvec([0.4, -0.2, 0.9]).as_matrix()
    T = make_T(R, [0.1, -0.3, 0.05])
    X = np.random.default_rng(1).normal(size=(9, 3))
    Y = tf.transform_points(T, X)
    assert np.allclose(Y, transform_points(torch.tensor(T)[None], torch.tensor(X)[None])[0].numpy())
    assert np.allclose(tf.transform_points(invert_T(T), Y), X)
    assert tf.transform_points(T, X.astype(np.float32)).dtype == np.float64  # no silent downcast


def test_yaw_of_reads_back_yaw_T():
    for yaw in (-2.5, 0.0, 0.7, 3.0):
        T = make_T(np.eye(3), [0.2, 0.1, 0.0]) @ yaw_T(yaw)
        assert yaw_of(T) == pytest.approx(yaw)


def test_hat_is_the_cross_product_and_exp_parts_are_se3_exp_blocks():
    """hat(w) x = w x x; se3_exp_parts gives se3_exp's R and V(omega) t without the 4x4, on
    both sides of the Taylor switch."""
    g = torch.Generator().manual_seed(3)
    w, x = (
        torch.randn(7, 3, generator=g, dtype=torch.float64),
        torch.randn(7, 3, generator=g, dtype=torch.float64),
    )
    assert torch.allclose((hat(w) @ x[:, :, None])[..., 0], torch.linalg.cross(w, x), atol=1e-12)
    xi = torch.cat((_twists(6, 3.0), _twists(6, 0.05, seed=1)))
    R, v = se3_exp_parts(xi)
    T = se3_exp(xi)
    assert torch.equal(T[:, :3, :3], R) and torch.equal(T[:, :3, 3], v)
    assert torch.allclose(R, so3_exp(xi[:, :3]), atol=1e-12)
    assert torch.allclose(v, (left_jacobian(xi[:, :3]) @ xi[:, 3:, None])[..., 0], atol=1e-12)
    assert torch.equal(T[:, 3], torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=torch.float64).expand(12, 4))
