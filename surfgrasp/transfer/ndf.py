"""NDF grasp transfer (Simeonov et al., ICRA 2022; docs/ndf.md).

The demonstration is encoded once: query points X fill a box around the gripper at the
demonstrated grasp T_O_G on the anchor, and their descriptors on the anchor's cloud are
the target. On a test cloud (encoded once), the pose of the query points is optimised:
x = R(w) (X - c) + t in the test cloud's centred model-unit frame, Adam on the axis-angle
w and the translation t (lr ``lr``), L1 between descriptors, from ``starts`` random
starts (uniform rotation, translation at the cloud's mean plus noise) in one batch, or from
given initial grasp poses (Table 2: the candidates around the expert grasp); the lowest
final loss wins. Clouds are encoded at the training density (``encode_points``, the mean
latent of ``encode_repeats`` subsamples: :func:`surfgrasp.ndf.model.encode_cloud`). The
grasp follows the query points: T_W_G = T_W_O' T_O_G with T_W_O' = [R, centre + t / u - R c].
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from surfgrasp.geometry.se3 import so3_exp, so3_log
from surfgrasp.ndf.config import NdfTransferConfig
from surfgrasp.ndf.model import (
    Latent,
    NdfNet,
    cloud_descriptors,
    descriptor_l1,
    encode_cloud,
    random_rotations,
)
from surfgrasp.transfer.result import GraspResult, pregrasp


@dataclass
class NdfDemo:
    """An encoded demonstration: query points in the anchor's frame O and their descriptors."""

    surface: str
    T_O_G: np.ndarray  # (4, 4) the demonstrated grasp [m]
    opening_m: float
    query_O: np.ndarray  # (Q, 3) metres
    target: torch.Tensor  # (Q, D) descriptors on the anchor cloud


def subsample(cloud: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    if len(cloud) <= n:
        return cloud
    return cloud[np.sort(rng.choice(len(cloud), size=n, replace=False))]


def gripper_query_points(T_O_G: np.ndarray, cfg: NdfTransferConfig, rng: np.random.Generator) -> np.ndarray:
    """(Q, 3) points uniform in the box around the gripper, in O."""
    half = np.asarray(cfg.query_half_extent_m, float)
    p_G = np.asarray(cfg.query_center_m, float) + rng.uniform(-1.0, 1.0, size=(cfg.query_points, 3)) * half
    return p_G @ T_O_G[:3, :3].T + T_O_G[:3, 3]


def encode_demo(
    net: NdfNet,
    anchor_cloud_O: np.ndarray,
    T_O_G: np.ndarray,
    opening_m: float,
    surface: str,
    cfg: NdfTransferConfig,
    seed: int,
) -> NdfDemo:
    """Descriptors of the query points around the demonstrated grasp on the anchor cloud."""
    rng = np.random.default_rng(seed)
    latent = encode_cloud(
        net, subsample(anchor_cloud_O, cfg.demo_points, rng), cfg.encode_points, cfg.encode_repeats, rng
    )
    query = gripper_query_points(T_O_G, cfg, rng)
    with torch.no_grad():
        target = cloud_descriptors(net, latent, latent.to_units(query)[None])[0]
    return NdfDemo(surface, np.asarray(T_O_G, float), float(opening_m), query, target)


def start_parameters(latent: Latent, demo: NdfDemo, T_W_G0: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    """(axis-angle w (S, 3), translation t (S, 3) [units]) whose grasps are T_W_G0 (S, 4, 4):
    the inverse of T_W_O' = [R, centre + t / u - R c] with T_W_O' = T_W_G0 inv(T_O_G)."""
    u, c = latent.units_per_m, demo.query_O.mean(0)
    T_W_O = np.asarray(T_W_G0, np.float64) @ np.linalg.inv(demo.T_O_G)
    R = T_W_O[:, :3, :3]
    t = (T_W_O[:, :3, 3] - latent.centre_m + R @ c) * u
    w = so3_log(torch.as_tensor(R, dtype=torch.float32))
    return w, torch.as_tensor(t, dtype=torch.float32)


def optimise_pose(
    net: NdfNet,
    latent: Latent,
    demo: NdfDemo,
    cfg: NdfTransferConfig,
    generator: torch.Generator,
    starts_T_W_G: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """(T_W_O' (4, 4) of the best start, final losses (S,), best start index); the starts are
    ``cfg.starts`` random poses, or the grasp poses ``starts_T_W_G`` (S, 4, 4) when given."""
    u = latent.units_per_m
    c = demo.query_O.mean(0)
    P = torch.as_tensor((demo.query_O - c) * u, dtype=torch.float32)  # (Q, 3) centred, units
    if starts_T_W_G is None:
        w0 = so3_log(random_rotations(cfg.starts, generator))
        t0 = torch.randn(cfg.starts, 3, generator=generator) * cfg.init_translation_std_m * u
    else:
        w0, t0 = start_parameters(latent, demo, starts_T_W_G)
    w, t = w0.clone().requires_grad_(True), t0.clone().requires_grad_(True)
    opt = torch.optim.Adam([w, t], lr=cfg.lr)
    for p in net.parameters():
        p.requires_grad_(False)

    def losses() -> torch.Tensor:
        x = P[None] @ so3_exp(w).transpose(1, 2) + t[:, None, :]
        return descriptor_l1(net, latent, x, demo.target)

    try:
        for _ in range(cfg.steps):
            opt.zero_grad(set_to_none=True)
            losses().sum().backward()  # the starts are independent: the sum's gradient is each one's own
            opt.step()
        with torch.no_grad():
            final = losses()
    finally:
        for p in net.parameters():
            p.requires_grad_(True)
    j = int(final.argmin())
    R = so3_exp(w.detach()[j : j + 1])[0].double().numpy()
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = latent.centre_m + t.detach()[j].double().numpy() / u - R @ c
    return T, final.numpy(), j


def transfer_ndf(
    net: NdfNet,
    demo: NdfDemo,
    cloud_W: np.ndarray,
    cfg: NdfTransferConfig,
    generator: torch.Generator,
    pregrasp_offset_m: float,
    method: str = "ndf",
    starts_T_W_G: np.ndarray | None = None,
) -> GraspResult:
    """NDF grasp on a cloud (N, 3) in W [m]; ``method`` labels the cloud ("ndf": scan, "ndf-cad");
    ``starts_T_W_G`` (S, 4, 4): initial grasp poses instead of ``cfg.starts`` random ones."""
    t0 = time.perf_counter()
    seed = int(torch.randint(2**31 - 1, (1,), generator=generator))
    rng = np.random.default_rng(seed)
    latent = encode_cloud(net, np.asarray(cloud_W, np.float64), cfg.encode_points, cfg.encode_repeats, rng)
    T_W_O, final, j = optimise_pose(net, latent, demo, cfg, generator, starts_T_W_G)
    T_W_G = T_W_O @ demo.T_O_G
    return GraspResult(
        method,
        demo.surface,
        T_W_G,
        pregrasp(T_W_G, pregrasp_offset_m),
        demo.opening_m,
        float(final[j]),
        True,
        time.perf_counter() - t0,
        {"start": j, "starts": len(final), "steps": cfg.steps, "start_losses": final.tolist()},
    )
