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


def hat(w: Tensor) -> Tensor:
    """Skew-symmetric matrices: (N, 3) -> (N, 3, 3) with ``hat(w) @ x = w x x``."""
    if w.shape[-1] != 3:
        raise ValueError(f"hat expects (..., 3), got {tuple(w.shape)}")
    x, y, z = w.unbind(-1)
    o = torch.zeros_like(x)
    rows = [torch.stack(r, -1) for r in ((o, -z, y), (z, o, -x), (-y, x, o))]
    return torch.stack(rows, -2)


def vee(W: Tensor) -> Tensor:
    """Inverse of :func:`hat`: (N, 3, 3) -> (N, 3) (uses the skew part only)."""
    return 0.5 * torch.stack(
        (W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]), -1
    )


def _coefficients(theta2: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """``sin t / t``, ``(1 - cos t) / t^2``, ``(t - sin t) / t^3`` for t^2 = theta2 (N,)."""
    small = theta2 < _TAYLOR_THETA2
    # Safe argument keeps the unused closed-form branch (and its gradient) finite.
    t2 = torch.where(small, torch.ones_like(theta2), theta2)
    t = torch.sqrt(t2)
    a = torch.sin(t) / t
    b = (1.0 - torch.cos(t)) / t2
    c = (t - torch.sin(t)) / (t2 * t)
    s = theta2
    a_s = 1.0 - s / 6.0 + s * s / 120.0 - s**3 / 5040.0
    b_s = 0.5 - s / 24.0 + s * s / 720.0 - s**3 / 40320.0
    c_s = 1.0 / 6.0 - s / 120.0 + s * s / 5040.0 - s**3 / 362880.0
    return torch.where(small, a_s, a), torch.where(small, b_s, b), torch.where(small, c_s, c)


def _check_last(x: Tensor, n: int, name: str) -> None:
    if x.dim() != 2 or x.shape[-1] != n:
        raise ValueError(f"{name} expects (N, {n}), got {tuple(x.shape)}")


def so3_exp(omega: Tensor) -> Tensor:
    """Rodrigues' formula: axis-angle (N, 3) [rad] -> rotation matrices (N, 3, 3)."""
    _check_last(omega, 3, "so3_exp")
    a, b, _ = _coefficients((omega * omega).sum(-1))
    W = hat(omega)
    eye = torch.eye(3, dtype=omega.dtype, device=omega.device).expand_as(W)
    return eye + a[:, None, None] * W + b[:, None, None] * (W @ W)


def left_jacobian(omega: Tensor) -> Tensor:
    """Left Jacobian of SO(3): (N, 3) -> (N, 3, 3), V = I + B [w] + C [w]^2."""
    _check_last(omega, 3, "left_jacobian")
    _, b, c = _coefficients((omega * omega).sum(-1))
    W = hat(omega)
    eye = torch.eye(3, dtype=omega.dtype, device=omega.device).expand_as(W)
    return eye + b[:, None, None] * W + c[:, None, None] * (W @ W)


def se3_exp(xi: Tensor) -> Tensor:
    """Exponential map: twists (N, 6) = [omega, t] -> 4x4 transforms (N, 4, 4).

    ``R = so3_exp(omega)``, translation ``v = V(omega) t``. Units follow the input
    (radians for omega, the caller's length unit for t).
    """
    _check_last(xi, 6, "se3_exp")
    omega, t = xi[:, :3], xi[:, 3:]
    R = so3_exp(omega)
    v = (left_jacobian(omega) @ t[:, :, None])[..., 0]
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
    a, _, _ = _coefficients(theta * theta)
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
