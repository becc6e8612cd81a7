"""Inference: fit the frozen local-surface model to a point cloud from K candidate frames.

All K candidates are optimised in one batch (tensor dim K). Per candidate the shape
code z (zeros), pose code beta (zeros) and scale code C (``scale0``, default ones) are
optimised so that the network's surface, seen through ``H = T_A_C`` (candidate-frame
points -> aligned frame A), fits the cloud: observed points have target 0, points uniform
in the padded bounding box have the unsigned distance to the cloud as target, and only
samples inside the sphere of radius r around A's origin count. Candidate losses are
summed, so (Adam being element-wise) each candidate evolves as if fitted alone.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import Tensor

from surfgrasp.geometry.se3 import se3_exp, se3_exp_parts, transform_points
from surfgrasp.models.local_surface import LocalSurfaceModel, refinement_matrix, sdf_unit_factor
from surfgrasp.training.config import FitConfig, PerturbConfig


@dataclass
class FitResult:
    """Per-candidate outcome. ``H_A_C`` maps candidate-frame points into A (includes scale);
    ``T_C0_A = T_C0_C @ inv(H_A_C)`` maps A-points into the cloud's frame C0."""

    errors: Tensor  # (K,) mean L1 inside the sphere [model units]; inf if too few samples or cloud points
    n_inside: Tensor  # (K,) samples inside the sphere at the end
    n_observed: Tensor  # (K,) of them, points of the cloud (at most n_surface)
    H_A_C: Tensor  # (K, 4, 4)
    T_C0_A: Tensor  # (K, 4, 4)
    T_C0_C: Tensor  # (K, 4, 4) candidate frames used
    shape_codes: Tensor  # (K, code_dim)
    beta: Tensor  # (K, 6)
    scale: Tensor  # (K, 3)
    best: int
    wall_time_s: float
    alive: Tensor | None = None  # (K,) bool: optimised to the end (not pruned)


def perturb_candidates(
    T_C0_B: Tensor, cfg: PerturbConfig, generator: torch.Generator
) -> tuple[Tensor, Tensor]:
    """Base frames (K0, 4, 4) -> candidate frames T_C0_C (K, 4, 4) and initial scales (K, 3).

    Candidate = base @ se3_exp(noise); with ``add_flip`` each is repeated @ Rx(pi).
    """
    T = torch.as_tensor(T_C0_B, dtype=torch.float32).repeat_interleave(cfg.n_per_base, 0)
    K = T.shape[0]
    T = T @ se3_exp(torch.randn(K, 6, generator=generator) * cfg.se3_std)
    u = torch.rand(K, 1 if cfg.isotropic_scale else 3, generator=generator)
    scale = (cfg.scale_min + u * (cfg.scale_max - cfg.scale_min)).expand(K, 3).clone()
    if cfg.add_flip:
        flip = torch.diag(torch.tensor([1.0, -1.0, -1.0, 1.0]))
        T, scale = torch.cat((T, T @ flip)), torch.cat((scale, scale))
    return T, scale


@contextlib.contextmanager
def frozen(model: torch.nn.Module):
    """Temporarily stop gradients into the network's own parameters."""
    flags = [p.requires_grad for p in model.parameters()]
    try:
        for p in model.parameters():
            p.requires_grad_(False)
        yield model
    finally:
        for p, f in zip(model.parameters(), flags):
            p.requires_grad_(f)


def _free_pool(cloud: np.ndarray, cfg: FitConfig, generator: torch.Generator) -> tuple[Tensor, Tensor]:
    """Uniform points (F, 3) in the padded bbox and their unsigned distance (F,) to the cloud."""
    lo, hi = cloud.min(0) - cfg.bbox_pad, cloud.max(0) + cfg.bbox_pad
    u = torch.rand(cfg.n_free_pool, 3, generator=generator, dtype=torch.float64).numpy()
    pts = lo + u * (hi - lo)
    dist = cKDTree(cloud).query(pts)[0]
    return torch.tensor(pts, dtype=torch.float32), torch.tensor(dist, dtype=torch.float32)


def _free_ball(
    T_C0_C: Tensor, cloud: np.ndarray, cfg: FitConfig, generator: torch.Generator
) -> tuple[Tensor, Tensor]:
    """Points (K, B, 3) uniform in a ball around each candidate's origin, in its own frame C,
    and their unsigned distance (K, B) to the cloud (M, 3) given in C0."""
    B, K = cfg.n_free_ball, T_C0_C.shape[0]
    u = torch.randn(B, 3, generator=generator)
    r = cfg.free_ball_factor * cfg.sphere_radius * torch.rand(B, 1, generator=generator) ** (1 / 3)
    ball_C = (u / u.norm(dim=1, keepdim=True).clamp_min(1e-9) * r).to(T_C0_C)
    ball_C0 = transform_points(T_C0_C, ball_C.expand(K, -1, 3))
    # Targets are clamped at loss.clamp_delta anyway; the bound keeps the search short for
    # points deep inside a hollow scan (a bag's body), which otherwise dominate the cost.
    dist = cKDTree(cloud).query(
        ball_C0.reshape(-1, 3).cpu().double().numpy(), distance_upper_bound=cfg.loss.clamp_delta
    )[0]
    dist = np.minimum(dist, cfg.loss.clamp_delta)
    return ball_C.expand(K, -1, 3), torch.tensor(dist, dtype=torch.float32, device=T_C0_C.device).reshape(
        K, B
    )


def _pick_inside(pts_C: Tensor, H: Tensor, priority: Tensor, n: int, radius: float) -> Tensor:
    """Indices (K, n) of a random subset of the points (K, P, 3) inside the sphere under H.

    ``priority`` (P,) is a fixed random permutation: each candidate takes the n
    highest-priority points inside its sphere (then the nearest outside ones when short),
    so the pick is uniform over the sphere and does not depend on the other candidates.
    """
    d = transform_points(H, pts_C).norm(dim=-1)
    P = d.shape[1]
    key = torch.where(d <= radius, priority.to(d), P + d * P)
    return key.topk(min(n, P), dim=1, largest=False).indices


class _Candidates(torch.nn.Module):
    """Per-candidate codes: z (K, code), beta (K, 6), C (K, 3)."""

    def __init__(self, K: int, code_dim: int, scale0: Tensor, fix_scale: bool):
        super().__init__()
        self.z = torch.nn.Parameter(torch.zeros(K, code_dim))
        self.beta = torch.nn.Parameter(torch.zeros(K, 6))
        self.scale = torch.nn.Parameter(scale0.clone(), requires_grad=not fix_scale)

    def H(self) -> Tensor:
        return refinement_matrix(self.beta, self.scale)

    def to_A(self, pts: Tensor) -> Tensor:
        """``transform_points(H, pts)`` for candidate-frame points (K, P, 3), without the 4x4
        matrices: ``R (C * X) + V t`` (fewer small kernels in the loop that runs it every step)."""
        R, v = se3_exp_parts(self.beta)
        return torch.baddbmm(v[:, None, :], pts * self.scale[:, None, :], R.transpose(-1, -2))


def _per_candidate_l1(
    model: LocalSurfaceModel, c: _Candidates, pts: Tensor, target: Tensor, n_cloud: int, cfg: FitConfig
) -> tuple[Tensor, Tensor, Tensor]:
    """Masked mean L1 (K,) of |pred| vs the unsigned target inside the sphere, the samples
    inside (K,) and the cloud's samples among them (K,): the first ``n_cloud`` columns of
    ``pts`` (:func:`_pick_samples`)."""
    XA = c.to_A(pts)
    pred = model(c.z, XA, None).abs()
    if cfg.loss.sdf_scale_correction:
        pred = pred / sdf_unit_factor(c.scale)
    d = cfg.loss.clamp_delta
    inside = (XA.detach().norm(dim=-1) <= cfg.sphere_radius).float()
    err = (pred.clamp(max=d) - target.clamp(max=d)).abs()
    n = inside.sum(1)
    return (err * inside).sum(1) / n.clamp_min(1.0), n, inside[:, :n_cloud].sum(1)


def _regularisers(c: _Candidates, cfg: FitConfig, prior: Tensor | None = None) -> Tensor:
    """(K,) weighted code, translation and scale terms; ``prior`` (K, 3): the scale codes'
    centres C_p (None: ones, the paper's ||C - 1||^2)."""
    code = (c.z * c.z).mean(1)
    trans = torch.relu(c.beta[:, 3:].norm(dim=-1) - cfg.loss.trans_margin) ** 2
    scale = ((c.scale - 1.0) ** 2 if prior is None else (c.scale / prior - 1.0) ** 2).sum(1)
    return cfg.loss.w_code * code + cfg.loss.w_trans * trans + cfg.w_scale * scale


def _valid(n_in: Tensor, n_obs: Tensor, cfg: FitConfig) -> Tensor:
    """(K,) bool: the sphere holds at least ``min_inside`` samples, of them at least
    ``min_surface_inside`` points of the cloud. A sphere over empty space (or beside the
    object, with only free space in it) averages its L1 over free-space points, which any
    surface far from them explains: a low error for a fit of nothing the camera saw."""
    return (n_in >= cfg.min_inside) & (n_obs >= cfg.min_surface_inside)


def _prune_rank(per_cand: Tensor, n_in: Tensor, n_obs: Tensor, cfg: FitConfig) -> Tensor:
    """(K,) pruning keys: the loss, but +inf where the sphere is not :func:`_valid`. Such a
    candidate is rejected at the end anyway; ranked by its raw (low) loss it would push the
    candidates that sit on the surface out of the batch."""
    return torch.where(_valid(n_in, n_obs, cfg), per_cand, torch.full_like(per_cand, float("inf")))


SnapshotFn = Callable[[int, Tensor, Tensor], None]
"""``on_snapshot(step, H_A_C (K, 4, 4), alive (K,) bool)``: all candidates' current
refinement (pruned ones frozen where they stopped), detached, on the CPU."""


class _Batch:
    """The candidates still being optimised: their codes, optimiser and frame-local samples."""

    def __init__(
        self,
        c: _Candidates,
        opt: torch.optim.Optimizer,
        idx: Tensor,
        surf_C: Tensor,
        free_C: Tensor,
        free_d: Tensor,
        prior: Tensor | None = None,
    ):
        self.c, self.opt, self.idx = c, opt, idx
        self.surf_C, self.free_C, self.free_d = surf_C, free_C, free_d
        self.prior = prior  # (K, 3) scale-code centres, or None (ones)

    def subset(self, keep: Tensor, cfg: FitConfig) -> _Batch:
        """The batch restricted to rows ``keep``, Adam's moments carried over."""
        old = self.c
        c = _Candidates(len(keep), old.z.shape[1], old.scale.detach()[keep], cfg.fix_scale).to(old.z.device)
        with torch.no_grad():
            c.z.copy_(old.z[keep])
            c.beta.copy_(old.beta[keep])
        opt = torch.optim.Adam([q for q in c.parameters() if q.requires_grad], lr=cfg.lr)
        for q_old, q_new in zip(old.parameters(), c.parameters()):
            st = self.opt.state.get(q_old)
            if st and q_new.requires_grad:
                opt.state[q_new] = {k: (v[keep].clone() if v.dim() > 0 else v.clone()) for k, v in st.items()}
        prior = None if self.prior is None else self.prior[keep]
        return _Batch(c, opt, self.idx[keep], self.surf_C[keep], self.free_C[keep], self.free_d[keep], prior)


def _pick_samples(b: _Batch, prio_s: Tensor, prio_f: Tensor, cfg: FitConfig) -> tuple[Tensor, Tensor, int]:
    """Points (K, n, 3) in each candidate frame, their unsigned-distance targets (K, n), and
    how many leading columns are cloud points (the free points follow)."""
    with torch.no_grad():
        H, r = b.c.H(), cfg.sphere_radius
        i_s = _pick_inside(b.surf_C, H, prio_s, cfg.n_surface, r)
        i_f = _pick_inside(b.free_C, H, prio_f, cfg.n_free, r)
    k = torch.arange(len(b.idx), device=H.device)[:, None]
    pts = torch.cat((b.surf_C[k, i_s], b.free_C[k, i_f]), 1)
    return pts, torch.cat((torch.zeros_like(i_s, dtype=torch.float32), b.free_d[k, i_f]), 1), i_s.shape[1]


def fit_candidates(
    model: LocalSurfaceModel,
    cloud: np.ndarray | Tensor,
    T_C0_C: Tensor,
    cfg: FitConfig,
    generator: torch.Generator,
    scale0: Tensor | None = None,
    device: str | torch.device = "cpu",
    on_snapshot: SnapshotFn | None = None,
    snapshot_every: int = 0,
    scale_prior: Tensor | None = None,
) -> FitResult:
    """Fit the frozen model to ``cloud`` (M, 3), given in frame C0 in model units, from
    candidate frames ``T_C0_C`` (K, 4, 4); ``scale0`` (K, 3) initial scale codes (ones).
    ``scale_prior`` (K, 3): the centres C_p of the scale regulariser ``w_scale ||C / C_p -
    1||^2`` (None: ones, the paper's ``||C - 1||^2``).

    With ``cfg.prune_after`` > 0 the batch shrinks to the ``cfg.prune_keep`` lowest-loss
    candidates after that many steps. ``on_snapshot`` is called every ``snapshot_every``
    steps (and at the end) with the current refinements, for traces.
    """
    t0 = time.perf_counter()
    device = torch.device(device)
    cloud_np = np.asarray(torch.as_tensor(cloud).detach().cpu(), dtype=np.float64)
    free, free_d = _free_pool(cloud_np, cfg, generator)
    T = torch.as_tensor(T_C0_C, dtype=torch.float32).to(device)
    K = T.shape[0]
    T_C_C0 = torch.linalg.inv(T)
    surf_C = transform_points(
        T_C_C0, torch.tensor(cloud_np, dtype=torch.float32, device=device).expand(K, -1, 3)
    )
    free_C = transform_points(T_C_C0, free.to(device).expand(K, -1, 3))
    free_d = free_d.to(device).expand(K, -1)
    if cfg.n_free_ball > 0:
        ball_C, ball_d = _free_ball(T, cloud_np, cfg, generator)
        free_C, free_d = torch.cat((free_C, ball_C), 1), torch.cat((free_d, ball_d), 1)
    s0 = torch.ones(K, 3) if scale0 is None else torch.as_tensor(scale0, dtype=torch.float32)
    c = _Candidates(K, model.cfg.code_dim, s0.to(device), cfg.fix_scale).to(device)
    opt = torch.optim.Adam([q for q in c.parameters() if q.requires_grad], lr=cfg.lr)
    prior = None if scale_prior is None else torch.as_tensor(scale_prior, dtype=torch.float32).to(device)
    if prior is not None and (prior.shape != (K, 3) or not bool((prior > 0).all())):
        raise ValueError(f"scale_prior must be ({K}, 3) and positive, got {tuple(prior.shape)}")
    b = _Batch(c, opt, torch.arange(K, device=device), surf_C, free_C, free_d, prior)
    final = _Final(c)
    model.eval()

    prio_s = torch.randperm(surf_C.shape[1], generator=generator).to(device)
    prio_f = torch.randperm(free_C.shape[1], generator=generator).to(device)
    with frozen(model):
        for step in range(cfg.steps):
            if step == 0 or (cfg.reselect_every > 0 and step % cfg.reselect_every == 0):
                pts, target, n_cloud = _pick_samples(b, prio_s, prio_f, cfg)
            if on_snapshot is not None and snapshot_every > 0 and step % snapshot_every == 0:
                on_snapshot(step, *final.snapshot(b))
            l1, n_in, n_seen = _per_candidate_l1(model, b.c, pts, target, n_cloud, cfg)
            per_cand = cfg.loss.w_sdf * l1 + _regularisers(b.c, cfg, b.prior)
            b.opt.zero_grad(set_to_none=True)
            per_cand.sum().backward()
            b.opt.step()
            if cfg.prune_after > 0 and step + 1 == cfg.prune_after and cfg.prune_keep < len(b.idx):
                rank = _prune_rank(per_cand.detach(), n_in, n_seen, cfg)
                keep = rank.topk(cfg.prune_keep, largest=False).indices
                final.store(b)
                b = b.subset(keep, cfg)
                pts, target = pts[keep], target[keep]
        with torch.no_grad():
            pts, target, n_cloud = _pick_samples(b, prio_s, prio_f, cfg)
            err, n_in, n_seen = _per_candidate_l1(model, b.c, pts, target, n_cloud, cfg)
    final.store(b, err, n_in, n_seen)
    if on_snapshot is not None:
        on_snapshot(cfg.steps, *final.snapshot(b))
    return _fit_result(final, T, cfg, time.perf_counter() - t0)


class _Final:
    """Codes and errors of all K candidates; pruned rows keep their state at pruning."""

    def __init__(self, c: _Candidates):
        K = c.z.shape[0]
        self.z, self.beta, self.scale = (
            c.z.detach().clone(),
            c.beta.detach().clone(),
            c.scale.detach().clone(),
        )
        self.err = torch.full((K,), float("inf"), device=c.z.device)
        self.n_in = torch.zeros(K, device=c.z.device)
        self.n_obs = torch.zeros(K, device=c.z.device)
        self.alive = torch.ones(K, dtype=torch.bool, device=c.z.device)

    def store(
        self, b: _Batch, err: Tensor | None = None, n_in: Tensor | None = None, n_obs: Tensor | None = None
    ) -> None:
        """Record the batch's rows; without errors they are being pruned (error stays inf)."""
        i = b.idx
        self.z[i], self.beta[i], self.scale[i] = b.c.z.detach(), b.c.beta.detach(), b.c.scale.detach()
        if err is None:
            self.alive[:] = False
        else:
            self.err[i], self.n_in[i], self.n_obs[i] = err, n_in, n_obs
            self.alive[i] = True

    def H(self) -> Tensor:
        return refinement_matrix(self.beta, self.scale)

    def snapshot(self, b: _Batch) -> tuple[Tensor, Tensor]:
        with torch.no_grad():
            H = self.H()
            H[b.idx] = b.c.H()
            alive = torch.zeros_like(self.alive)
            alive[b.idx] = True
        return H.cpu(), alive.cpu()


def _fit_result(f: _Final, T_C0_C: Tensor, cfg: FitConfig, wall: float) -> FitResult:
    err = torch.where(_valid(f.n_in, f.n_obs, cfg), f.err, torch.full_like(f.err, float("inf")))
    H = f.H()
    return FitResult(
        errors=err.cpu(),
        n_inside=f.n_in.cpu(),
        n_observed=f.n_obs.cpu(),
        H_A_C=H.cpu(),
        T_C0_A=(T_C0_C @ torch.linalg.inv(H)).cpu(),
        T_C0_C=T_C0_C.cpu(),
        shape_codes=f.z.cpu(),
        beta=f.beta.cpu(),
        scale=f.scale.cpu(),
        best=int(torch.argmin(err)),
        wall_time_s=wall,
        alive=f.alive.cpu(),
    )
