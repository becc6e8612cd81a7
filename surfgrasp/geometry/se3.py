"""Batched SO(3)/SE(3) exponential and logarithm maps (torch, differentiable).

Layout: a twist ``xi`` is ``(N, 6) = [omega (3), t (3)]`` (rotation first, as the
authors' release). ``se3_exp`` returns column-vector 4x4 matrices
``T = [[R, V t], [0, 1]]`` with ``R = exp([omega]_x)`` (Rodrigues) and ``V`` the left
Jacobian of SO(3). Near ``theta = 0`` the trigonometric coefficients switch to Taylor
series, so values *and* gradients are finite at (and around) the identity.
"""

from __future__ import annotations

import torch
from torch import Tensor

# theta^2 below which the coefficients use Taylor series: the closed forms lose about
# half of float32's digits to cancellation for theta < 0.1, the series (to theta^6) are
# exact to float64 precision there.
_TAYLOR_THETA2 = 1e-2
# Above this angle the log map takes the axis from the symmetric part of R, because
# sin(theta) -> 0 makes the skew part useless near pi.
_NEAR_PI = 2.5


# hat(w) = w @ _HAT reshaped to 3x3: one matmul, so that the fitting loop (which builds a
# rotation every step) spends one kernel and one backward node on it, not a dozen.
_HAT = torch.tensor(
    [
        [0, 0, 0, 0, 0, -1, 0, 1, 0],
        [0, 0, 1, 0, 0, 0, -1, 0, 0],
        [0, -1, 0, 1, 0, 0, 0, 0, 0],
    ],
    dtype=torch.float32,
)


def hat(w: Tensor) -> Tensor:
    """Skew-symmetric matrices: (..., 3) -> (..., 3, 3) with ``hat(w) @ x = w x x``."""
    if w.shape[-1] != 3:
        raise ValueError(f"hat expects (..., 3), got {tuple(w.shape)}")
    return (w @ _HAT.to(w)).unflatten(-1, (3, 3))


def vee(W: Tensor) -> Tensor:
    """Inverse of :func:`hat`: (N, 3, 3) -> (N, 3) (uses the skew part only)."""
    return 0.5 * torch.stack(
        (W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]), -1
    )


# Taylor coefficients of 1, s, s^2, s^3 (s = theta^2) of the three coefficients, one column each.
_SERIES = torch.tensor(
    [
        [1.0, 0.5, 1.0 / 6.0],
        [-1.0 / 6.0, -1.0 / 24.0, -1.0 / 120.0],
        [1.0 / 120.0, 1.0 / 720.0, 1.0 / 5040.0],
        [-1.0 / 5040.0, -1.0 / 40320.0, -1.0 / 362880.0],
    ],
    dtype=torch.float64,
)


def _coefficients(theta2: Tensor) -> Tensor:
    """(N, 3): ``sin t / t``, ``(1 - cos t) / t^2``, ``(t - sin t) / t^3`` for t^2 = theta2 (N,)."""
    small = theta2 < _TAYLOR_THETA2
    # Safe argument keeps the unused closed-form branch (and its gradient) finite.
    t2 = torch.where(small, torch.ones_like(theta2), theta2)
    t = torch.sqrt(t2)
    sin = torch.sin(t)
    closed = torch.stack((sin / t, (1.0 - torch.cos(t)) / t2, (t - sin) / (t2 * t)), -1)
    s = theta2[:, None]
    series = torch.cat((torch.ones_like(s), s, s * s, s * s * s), -1) @ _SERIES.to(theta2)
    return torch.where(small[:, None], series, closed)


def _check_last(x: Tensor, n: int, name: str) -> None:
    if x.dim() != 2 or x.shape[-1] != n:
        raise ValueError(f"{name} expects (N, {n}), got {tuple(x.shape)}")


def _exp_terms(omega: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """``hat(omega)`` (N, 3, 3), its square and the coefficients (N, 3, 1, 1) of
    :func:`_coefficients`, computed once for both R and V."""
    W = hat(omega)
    return W, W @ W, _coefficients((omega * omega).sum(-1))[..., None, None]


def so3_exp(omega: Tensor) -> Tensor:
    """Rodrigues' formula: axis-angle (N, 3) [rad] -> rotation matrices (N, 3, 3)."""
    _check_last(omega, 3, "so3_exp")
    W, WW, k = _exp_terms(omega)
    return torch.eye(3, dtype=omega.dtype, device=omega.device) + k[:, 0] * W + k[:, 1] * WW


def left_jacobian(omega: Tensor) -> Tensor:
    """Left Jacobian of SO(3): (N, 3) -> (N, 3, 3), V = I + B [w] + C [w]^2."""
    _check_last(omega, 3, "left_jacobian")
    W, WW, k = _exp_terms(omega)
    return torch.eye(3, dtype=omega.dtype, device=omega.device) + k[:, 1] * W + k[:, 2] * WW


def se3_exp_parts(xi: Tensor) -> tuple[Tensor, Tensor]:
    """The rotation R (N, 3, 3) and translation ``v = V(omega) t`` (N, 3) of :func:`se3_exp`,
    without assembling 4x4 matrices (the fitting loop applies them to points directly)."""
    _check_last(xi, 6, "se3_exp")
    omega, t = xi.split(3, -1)
    W, WW, k = _exp_terms(omega)
    eye = torch.eye(3, dtype=xi.dtype, device=xi.device)
    R = eye + k[:, 0] * W + k[:, 1] * WW
    v = ((eye + k[:, 1] * W + k[:, 2] * WW) @ t[:, :, None])[..., 0]
    return R, v


def se3_exp(xi: Tensor) -> Tensor:
    """Exponential map: twists (N, 6) = [omega, t] -> 4x4 transforms (N, 4, 4).

    ``R = so3_exp(omega)``, translation ``v = V(omega) t``. Units follow the input
    (radians for omega, the caller's length unit for t).
    """
    R, v = se3_exp_parts(xi)
    top = torch.cat((R, v[:, :, None]), -1)
    bottom = torch.zeros(xi.shape[0], 1, 4, dtype=xi.dtype, device=xi.device)
    bottom[..., 3] = 1.0
    return torch.cat((top, bottom), -2)


def so3_log(R: Tensor) -> Tensor:
    """Logarithm map: rotations (N, 3, 3) -> axis-angle (N, 3), angle in [0, pi]."""
    if R.dim() != 3 or R.shape[-2:] != (3, 3):
        raise ValueError(f"so3_log expects (N, 3, 3), got {tuple(R.shape)}")
    cos = ((R.diagonal(dim1=-2, dim2=-1).sum(-1) - 1.0) * 0.5).clamp(-1.0, 1.0)
    theta = torch.arccos(cos)
    s = vee(R)  # sin(theta) * axis
    a = _coefficients(theta * theta)[:, 0]
    w_generic = s / a[:, None]
    # Near pi: (R + R^T)/2 - cos I = (1 - cos) a a^T; take the column with the largest
    # diagonal (best conditioned) and fix the sign of the axis with the skew part.
    M = 0.5 * (R + R.transpose(-1, -2)) - cos[:, None, None] * torch.eye(3, dtype=R.dtype, device=R.device)
    k = M.diagonal(dim1=-2, dim2=-1).argmax(-1)
    col = M.gather(-1, k[:, None, None].expand(-1, 3, 1))[..., 0]
    axis = col / col.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    sign = torch.where((axis * s).sum(-1) < 0, -1.0, 1.0).to(R.dtype)
    w_pi = axis * (sign * theta)[:, None]
    return torch.where((theta > _NEAR_PI)[:, None], w_pi, w_generic)


def se3_log(T: Tensor) -> Tensor:
    """Logarithm map: 4x4 rigid transforms (N, 4, 4) -> twists (N, 6) = [omega, t]."""
    if T.dim() != 3 or T.shape[-2:] != (4, 4):
        raise ValueError(f"se3_log expects (N, 4, 4), got {tuple(T.shape)}")
    omega = so3_log(T[:, :3, :3])
    t = torch.linalg.solve(left_jacobian(omega), T[:, :3, 3:])[..., 0]
    return torch.cat((omega, t), -1)


def transform_points(T: Tensor, X: Tensor) -> Tensor:
    """Apply (B, 4, 4) affine transforms to points (B, P, 3): returns ``T [X 1]^T`` (B, P, 3)."""
    return X @ T[:, :3, :3].transpose(-1, -2) + T[:, None, :3, 3]
