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


_PAD = 1.0e6  # coordinate of padding points: outside every sphere, so never counted


def _pick_inside(pts_C: Tensor, H: Tensor, priority: Tensor, P: Tensor, n: int, radius: float) -> Tensor:
    """Indices (K, n) of a random subset of the points (K, P, 3) inside the sphere under H.

    ``priority`` (K, P) is per row a fixed random permutation of its object's points and
    ``P`` (K, 1) their number (rows of a batch of several objects are padded with far
    points, which sort last): each candidate takes the n highest-priority points inside its
    sphere (then the nearest outside ones when short), so the pick is uniform over the sphere
    and does not depend on the other candidates.
    """
    d = transform_points(H, pts_C).norm(dim=-1)
    key = torch.where(d <= radius, priority, P + d * P)
    return key.topk(min(n, d.shape[1]), dim=1, largest=False).indices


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


@dataclass
class FitProblem:
    """One cloud to fit, for :func:`fit_many`: the cloud (M, 3) in frame C0 in model units,
    the candidate frames ``T_C0_C`` (K, 4, 4), the generator of its random draws, initial
    scale codes ``scale0`` (K, 3) (ones) and the scale regulariser's centres ``scale_prior``
    (K, 3) (ones), and ``on_snapshot`` for traces (every ``snapshot_every`` steps)."""

    cloud: np.ndarray | Tensor
    T_C0_C: Tensor
    generator: torch.Generator
    scale0: Tensor | None = None
    scale_prior: Tensor | None = None
    on_snapshot: SnapshotFn | None = None


@dataclass
class _Rows:
    """Per-row (candidate) samples of a batch: frame-local cloud and free points, targets,
    point priorities and counts, the scale centres and the problem each row belongs to."""

    surf_C: Tensor  # (R, M, 3), padded with far points past each object's own M_i
    free_C: Tensor  # (R, F, 3)
    free_d: Tensor  # (R, F)
    prio_s: Tensor  # (R, M) float priorities of the cloud points
    n_s: Tensor  # (R, 1) float: the row's object's number of cloud points M_i
    prio_f: Tensor  # (R, F)
    n_f: Tensor  # (R, 1)
    prior: Tensor  # (R, 3) scale-code centres (ones: the paper's ||C - 1||^2)
    owner: Tensor  # (R,) index of the problem

    def __getitem__(self, keep: Tensor) -> _Rows:
        return _Rows(*(getattr(self, f)[keep] for f in self.__dataclass_fields__))


class _Batch:
    """The candidates still being optimised: their codes, optimiser and rows' samples."""

    def __init__(self, c: _Candidates, opt: torch.optim.Optimizer, idx: Tensor, rows: _Rows):
        self.c, self.opt, self.idx, self.rows = c, opt, idx, rows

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
        return _Batch(c, opt, self.idx[keep], self.rows[keep])


def _pick_samples(b: _Batch, cfg: FitConfig) -> tuple[Tensor, Tensor, int]:
    """Points (K, n, 3) in each candidate frame, their unsigned-distance targets (K, n), and
    how many leading columns are cloud points (the free points follow)."""
    r = b.rows
    with torch.no_grad():
        H, radius = b.c.H(), cfg.sphere_radius
        i_s = _pick_inside(r.surf_C, H, r.prio_s, r.n_s, cfg.n_surface, radius)
        i_f = _pick_inside(r.free_C, H, r.prio_f, r.n_f, cfg.n_free, radius)
    k = torch.arange(len(b.idx), device=H.device)[:, None]
    pts = torch.cat((r.surf_C[k, i_s], r.free_C[k, i_f]), 1)
    return pts, torch.cat((torch.zeros_like(i_s, dtype=torch.float32), r.free_d[k, i_f]), 1), i_s.shape[1]


def _problem_rows(
    p: FitProblem, cfg: FitConfig, device: torch.device, owner: int
) -> tuple[Tensor, Tensor, _Rows]:
    """A problem's candidate frames (K, 4, 4), initial scales (K, 3) and rows (its random
    draws in a fixed order: free pool, free ball, the two priority permutations)."""
    generator = p.generator
    cloud_np = np.asarray(torch.as_tensor(p.cloud).detach().cpu(), dtype=np.float64)
    free, free_d = _free_pool(cloud_np, cfg, generator)
    T = torch.as_tensor(p.T_C0_C, dtype=torch.float32).to(device)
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
    s0 = torch.ones(K, 3) if p.scale0 is None else torch.as_tensor(p.scale0, dtype=torch.float32)
    prior = torch.ones(K, 3) if p.scale_prior is None else torch.as_tensor(p.scale_prior, dtype=torch.float32)
    if prior.shape != (K, 3) or not bool((prior > 0).all()):
        raise ValueError(f"scale_prior must be ({K}, 3) and positive, got {tuple(prior.shape)}")
    M, F = surf_C.shape[1], free_C.shape[1]
    prio_s = torch.randperm(M, generator=generator).to(device=device, dtype=torch.float32)
    prio_f = torch.randperm(F, generator=generator).to(device=device, dtype=torch.float32)
    rows = _Rows(
        surf_C,
        free_C,
        free_d,
        prio_s.expand(K, -1),
        torch.full((K, 1), float(M), device=device),
        prio_f.expand(K, -1),
        torch.full((K, 1), float(F), device=device),
        prior.to(device),
        torch.full((K,), owner, dtype=torch.long, device=device),
    )
    return T, s0.to(device), rows


def _stack_rows(rows: list[_Rows]) -> _Rows:
    """The problems' rows as one batch, cloud points padded to the largest cloud."""
    M = max(r.surf_C.shape[1] for r in rows)

    def pad(t: Tensor, value: float) -> Tensor:
        return torch.nn.functional.pad(
            t, (0, 0, 0, M - t.shape[1]) if t.dim() == 3 else (0, M - t.shape[1]), value=value
        )

    return _Rows(
        torch.cat([pad(r.surf_C, _PAD) for r in rows]),
        torch.cat([r.free_C for r in rows]),
        torch.cat([r.free_d for r in rows]),
        torch.cat([pad(r.prio_s, 0.0) for r in rows]),
        *(torch.cat([getattr(r, f) for r in rows]) for f in ("n_s", "prio_f", "n_f", "prior", "owner")),
    )


def _prune_keep(rank: Tensor, owner: Tensor, keep_n: int) -> Tensor | None:
    """Rows to keep: per problem its ``keep_n`` lowest ranks (all rows of a problem with no
    more); None when no problem has more than ``keep_n`` rows."""
    keep, pruned = [], False
    for p in torch.unique(owner).tolist():
        rows = (owner == p).nonzero().squeeze(1)
        if keep_n < len(rows):
            rows, pruned = rows[rank[rows].topk(keep_n, largest=False).indices], True
        keep.append(rows)
    return torch.cat(keep) if pruned else None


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
    problem = FitProblem(cloud, T_C0_C, generator, scale0, scale_prior, on_snapshot)
    return fit_many(model, [problem], cfg, device, snapshot_every)[0]


def fit_many(
    model: LocalSurfaceModel,
    problems: list[FitProblem],
    cfg: FitConfig,
    device: str | torch.device = "cpu",
    snapshot_every: int = 0,
) -> list[FitResult]:
    """:func:`fit_candidates` of several clouds in one optimisation: their candidates are
    rows of one batch, so each step's fixed cost (a few hundred small kernels, about 3 ms on
    one core) is paid once for all of them. Rows are independent (candidate losses are
    summed, Adam is element-wise, each problem draws from its own generator in the order of
    a fit alone, and pruning ranks a problem's own candidates), so each result is the one of
    fitting that cloud alone, up to float rounding. ``wall_time_s`` of each result is the
    batch's wall time over the number of problems."""
    if not problems:
        return []
    t0 = time.perf_counter()
    device = torch.device(device)
    frames, scales, parts = zip(*(_problem_rows(p, cfg, device, i) for i, p in enumerate(problems)))
    sizes = [len(T) for T in frames]
    offsets = np.cumsum([0] + sizes)
    rows = parts[0] if len(parts) == 1 else _stack_rows(list(parts))
    R = int(offsets[-1])
    c = _Candidates(R, model.cfg.code_dim, torch.cat(scales), cfg.fix_scale).to(device)
    opt = torch.optim.Adam([q for q in c.parameters() if q.requires_grad], lr=cfg.lr)
    b = _Batch(c, opt, torch.arange(R, device=device), rows)
    final = _Final(c)
    model.eval()

    def snapshot(step: int) -> None:
        if not any(p.on_snapshot is not None for p in problems):
            return
        H, alive = final.snapshot(b)
        for i, p in enumerate(problems):
            if p.on_snapshot is not None:
                p.on_snapshot(step, H[offsets[i] : offsets[i + 1]], alive[offsets[i] : offsets[i + 1]])

    with frozen(model):
        for step in range(cfg.steps):
            if step == 0 or (cfg.reselect_every > 0 and step % cfg.reselect_every == 0):
                pts, target, n_cloud = _pick_samples(b, cfg)
            if snapshot_every > 0 and step % snapshot_every == 0:
                snapshot(step)
            l1, n_in, n_seen = _per_candidate_l1(model, b.c, pts, target, n_cloud, cfg)
            per_cand = cfg.loss.w_sdf * l1 + _regularisers(b.c, cfg, b.rows.prior)
            b.opt.zero_grad(set_to_none=True)
            per_cand.sum().backward()
            b.opt.step()
            if cfg.prune_after > 0 and step + 1 == cfg.prune_after:
                keep = _prune_keep(
                    _prune_rank(per_cand.detach(), n_in, n_seen, cfg), b.rows.owner, cfg.prune_keep
                )
                if keep is not None:
                    final.store(b)
                    b = b.subset(keep, cfg)
                    pts, target = pts[keep], target[keep]
        with torch.no_grad():
            pts, target, n_cloud = _pick_samples(b, cfg)
            err, n_in, n_seen = _per_candidate_l1(model, b.c, pts, target, n_cloud, cfg)
    final.store(b, err, n_in, n_seen)
    snapshot(cfg.steps)
    wall = (time.perf_counter() - t0) / len(problems)
    return [
        _fit_result(final, slice(offsets[i], offsets[i + 1]), frames[i], cfg, wall)
        for i in range(len(problems))
    ]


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


def _fit_result(f: _Final, rows: slice, T_C0_C: Tensor, cfg: FitConfig, wall: float) -> FitResult:
    """The result of one problem: rows ``rows`` of the batch."""
    valid = _valid(f.n_in[rows], f.n_obs[rows], cfg)
    err = torch.where(valid, f.err[rows], torch.full_like(f.err[rows], float("inf")))
    H = refinement_matrix(f.beta[rows], f.scale[rows])
    return FitResult(
        errors=err.cpu(),
        n_inside=f.n_in[rows].cpu(),
        n_observed=f.n_obs[rows].cpu(),
        H_A_C=H.cpu(),
        T_C0_A=(T_C0_C @ torch.linalg.inv(H)).cpu(),
        T_C0_C=T_C0_C.cpu(),
        shape_codes=f.z[rows].cpu(),
        beta=f.beta[rows].cpu(),
        scale=f.scale[rows].cpu(),
        best=int(torch.argmin(err)),
        wall_time_s=wall,
        alive=f.alive[rows].cpu(),
    )
