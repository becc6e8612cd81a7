"""Auto-decoder training of one local-surface model with self-aligning refinement codes.

Each step: pick ``batch_shapes`` shapes, map their samples (frame D) into the aligned
frame A with the current ``H_i = T_A_D``, draw a fixed, category-balanced count among
the samples inside the sphere of radius r around A's origin (the selection is refreshed
every ``reselect_every`` steps), and minimise
``w_sdf L1(clamp(pred), clamp(sdf)) + w_code mean(z^2) + w_trans mean(relu(|t| - margin)^2)``.
Independent of file formats: the caller passes a :class:`LocalSurfaceData`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from torch import Tensor
from tqdm.auto import tqdm

from surfgrasp.geometry.se3 import transform_points
from surfgrasp.models.local_surface import LatentCodes, LocalSurfaceModel, sdf_unit_factor
from surfgrasp.training import checkpoint as ckpt
from surfgrasp.training.config import TrainConfig
from surfgrasp.training.sampling import (
    LocalSurfaceData,
    category_masks,
    draw_indices,
    inside_sphere,
    split_counts,
)


@dataclass
class TrainResult:
    """Outcome of a run. H maps D-points into A: ``H = T_A_D`` (paper: ``T_DA = inv(H)``)."""

    steps: int
    metrics: dict[str, float]
    shape_codes: Tensor  # (S, code_dim)
    beta: Tensor  # (S, 6) effective [omega, t] (anchor: zeros)
    scale: Tensor  # (S, 3) effective C (anchor: ones)
    H: Tensor  # (S, 4, 4) T_A_D per shape
    # the whole training's, every resumed run summed (nan: resumed from a checkpoint without it)
    wall_time_s: float
    codes: LatentCodes
    resumed_at: int = 0  # the step this call started from (0: from scratch)


StepHook = Callable[[int, dict[str, float]], None]
SnapshotHook = Callable[[int, LocalSurfaceModel, LatentCodes], None]


def make_optimizer(model: LocalSurfaceModel, codes: LatentCodes, cfg: TrainConfig) -> torch.optim.Adam:
    """One Adam with three lr groups: networks, shape codes, pose + scale codes.

    The fused implementation does one pass over each tensor: the same update, about 4x
    faster on a CPU core for the large Hyper-Net of ``model.hyper.mode: full`` (13.7 M
    parameters at the demo's sizes), whose step is otherwise mostly the optimiser's."""
    refine = [p for p in (codes.refine.beta, codes.refine.scale) if p.requires_grad]
    groups = [
        {"params": list(model.parameters()), "lr": cfg.lr_net},
        {"params": [codes.shape_codes], "lr": cfg.lr_codes},
        {"params": refine, "lr": cfg.lr_pose},
    ]
    return torch.optim.Adam([g for g in groups if g["params"]], fused=True)


def loss_terms(
    model: LocalSurfaceModel,
    codes: LatentCodes,
    pts: Tensor,
    sdf: Tensor,
    idx: Tensor,
    progress: float,
    cfg: TrainConfig,
) -> dict[str, Tensor]:
    """Loss of shapes ``idx`` (B,) on samples pts (B, n, 3) in D with targets sdf (B, n)."""
    beta, scale = codes.refine.effective(idx)
    H = codes.refine.H(idx)
    z = codes.shape_codes[idx]
    pred = model(z, transform_points(H, pts), progress)
    w = cfg.loss
    if w.sdf_scale_correction:
        pred = pred / sdf_unit_factor(scale)
    d = w.clamp_delta
    l_sdf = (pred.clamp(-d, d) - sdf.clamp(-d, d)).abs().mean()
    l_code = (z * z).mean()
    l_trans = (torch.relu(beta[:, 3:].norm(dim=-1) - w.trans_margin) ** 2).mean()
    total = w.w_sdf * l_sdf + w.w_code * l_code + w.w_trans * l_trans
    return {"loss": total, "sdf_l1": l_sdf, "code_reg": l_code, "trans_reg": l_trans}


class _Loop:
    """Mutable state of one run (kept small so that a checkpoint captures all of it)."""

    def __init__(
        self,
        model: LocalSurfaceModel,
        data: LocalSurfaceData,
        cfg: TrainConfig,
        generator: torch.Generator,
        device: torch.device,
        state: dict[str, list] | None = None,
        init_scale: Tensor | None = None,
    ):
        self.model, self.cfg, self.gen, self.device = model, cfg, generator, device
        self.state = state if state is not None else {}
        self.last_metrics: dict[str, float] = {}
        self.data_cpu = data
        self.data = data.to(device)
        anchor = cfg.anchor if cfg.anchor >= 0 else None
        self.codes = LatentCodes(
            data.n_shapes,
            model.cfg.code_dim,
            cfg.code_std,
            cfg.fix_pose,
            cfg.fix_scale,
            anchor,
            generator,
            init_scale,
        ).to(device)
        self.opt = make_optimizer(model, self.codes, cfg)
        self.masks = category_masks(data)
        self.counts = split_counts(cfg.samples_per_shape, cfg.frac_surface, cfg.frac_positive)
        epoch = math.ceil(data.n_shapes / cfg.batch_shapes)
        self.reselect_every = cfg.reselect_every if cfg.reselect_every > 0 else epoch
        self.inside = torch.zeros(data.sdf.shape, dtype=torch.bool)
        self.step = 0
        self.prior_s = 0.0  # wall seconds of the runs before this one (a resumed checkpoint's)
        self.t0 = time.perf_counter()

    def elapsed_s(self) -> float:
        """Wall seconds of the whole training so far, this run included."""
        return self.prior_s + time.perf_counter() - self.t0

    def modules(self) -> dict[str, torch.nn.Module]:
        return {"model": self.model, "codes": self.codes}

    def save(self, directory: Path) -> None:
        ckpt.save_checkpoint(
            directory,
            self.step,
            self.modules(),
            {"opt": self.opt},
            {"sampler": self.gen},
            {"inside": self.inside.to(torch.uint8)},
            {
                "train_config": asdict(self.cfg),
                "last_metrics": self.last_metrics,
                "caller_state": self.state,
                "train_wall_s": self.elapsed_s(),
            },
            self.cfg.keep_checkpoints,
        )

    def try_resume(self, directory: Path) -> bool:
        c = ckpt.load_latest(directory)
        if c is None:
            return False
        ckpt.restore(c, self.modules(), {"opt": self.opt}, {"sampler": self.gen})
        self.inside = c.tensors["inside"].bool()
        self.step = c.step
        scalars = c.meta.get("scalars", {})
        self.last_metrics = dict(scalars.get("last_metrics", {}))
        self.prior_s = float(scalars.get("train_wall_s", float("nan")))
        for key, saved in scalars.get("caller_state", {}).items():
            if isinstance(self.state.get(key), list):
                self.state[key][:] = saved
        return True

    def reselect(self) -> None:
        with torch.no_grad():
            H = self.codes.refine.H()
            self.inside = (inside_sphere(self.data.points, H, self.cfg.sphere_radius) & self.data.valid).cpu()

    def one_step(self) -> dict[str, float]:
        cfg, S = self.cfg, self.data.n_shapes
        if self.step % self.reselect_every == 0:
            self.reselect()
        idx = torch.randperm(S, generator=self.gen)[: min(cfg.batch_shapes, S)]
        sel = draw_indices(self.inside, self.masks, self.counts, idx, self.data_cpu.valid, self.gen)
        idx_d, sel_d = idx.to(self.device), sel.to(self.device)
        pts = self.data.points[idx_d[:, None], sel_d]
        sdf = self.data.sdf[idx_d[:, None], sel_d]
        terms = loss_terms(self.model, self.codes, pts, sdf, idx_d, self.step / cfg.total_steps, cfg)
        self.opt.zero_grad(set_to_none=True)
        terms["loss"].backward()
        self.opt.step()
        self.step += 1
        metrics = {k: float(v.detach()) for k, v in terms.items()}
        metrics["frac_inside"] = float(self.inside.float().mean())
        self.last_metrics = metrics
        return metrics


def train_local_surface(
    model: LocalSurfaceModel,
    data: LocalSurfaceData,
    cfg: TrainConfig,
    generator: torch.Generator,
    device: str | torch.device = "cpu",
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    on_step: StepHook | None = None,
    on_snapshot: SnapshotHook | None = None,
    state: dict[str, list] | None = None,
    label: str = "train",
    init_scale: Tensor | None = None,
) -> TrainResult:
    """Train ``model`` (in place) and the per-shape codes on ``data`` (frame D, model units).

    ``generator`` (CPU) seeds the code init and every random draw; with ``resume`` the run
    continues from the newest checkpoint in ``checkpoint_dir`` and, on CPU, ends
    bit-identical to an uninterrupted run. ``on_step(step, metrics)`` runs after each
    step (step = steps done), ``on_snapshot(step, model, codes)`` every ``snapshot_every``.
    ``state``: the caller's JSON-serialisable lists (a monitor's history), saved with every
    checkpoint and restored in place on resume, so that a resumed run (even one with no
    steps left) reports what an uninterrupted one would; so are the last step's metrics and
    the training's wall time (``TrainResult.wall_time_s``: every run's time, summed).
    ``init_scale`` (S,): each shape's isotropic scale code at the start (default ones).
    """
    device = torch.device(device)
    model.to(device).train()
    loop = _Loop(model, data, cfg, generator, device, state, init_scale)
    ck_dir = Path(checkpoint_dir) if checkpoint_dir is not None else None
    if resume and ck_dir is not None:
        loop.try_resume(ck_dir)
    resumed_at = loop.step
    end = min(cfg.total_steps, cfg.max_steps) if cfg.max_steps > 0 else cfg.total_steps
    metrics: dict[str, float] = dict(loop.last_metrics)
    bar = tqdm(total=end, initial=loop.step, disable=not cfg.progress_bar, desc=label)
    while loop.step < end:
        metrics = loop.one_step()
        s = loop.step
        if on_step is not None:
            on_step(s, metrics)
        if on_snapshot is not None and cfg.snapshot_every > 0 and s % cfg.snapshot_every == 0:
            on_snapshot(s, model, loop.codes)
        if ck_dir is not None and cfg.checkpoint_every > 0 and s % cfg.checkpoint_every == 0:
            loop.save(ck_dir)  # after the hooks: the snapshot of step s is in the saved state
        bar.update(1)
        bar.set_postfix(loss=f"{metrics['loss']:.3g}", refresh=False)
    bar.close()
    if ck_dir is not None:
        loop.save(ck_dir)
    return _result(loop, metrics, loop.elapsed_s(), resumed_at)


def _result(loop: _Loop, metrics: dict[str, float], wall: float, resumed_at: int) -> TrainResult:
    with torch.no_grad():
        beta, scale = loop.codes.refine.effective()
        H = loop.codes.refine.H()
    return TrainResult(
        steps=loop.step,
        metrics=metrics,
        shape_codes=loop.codes.shape_codes.detach().clone(),
        beta=beta.detach().clone(),
        scale=scale.detach().clone(),
        H=H.detach().clone(),
        wall_time_s=wall,
        codes=loop.codes,
        resumed_at=resumed_at,
    )
