"""Stage `align`: whole-object self-alignment, the paper's Table 1 (docs/method.md#evaluation).

Frames and units (docs/align.md): ``O`` an object's canonical mesh frame (metres); ``N``
the same frame normalised to the unit sphere, ``x_N = (x_O - norm_center) / norm_scale``
(unit-sphere units, used everywhere below); ``D`` the perturbed frame the model sees,
``x_D = T_D_N x_N``, with ``T_D_N`` a random rotation about N's origin (random axis,
angle uniform up to ``max_angle_deg``) and a translation (random direction, length
uniform up to ``max_translation``). The anchor (first shape) is not perturbed, so the
aligned frame A equals N and a perfect model learns ``H_i = T_A_D = inv(T_D_N_i)``.
"""

from __future__ import annotations

import logging
import time
import zlib
from dataclasses import dataclass, replace

import numpy as np
import torch
import trimesh
from scipy.spatial.transform import Rotation

from surfgrasp import io
from surfgrasp.artifacts import (
    ALIGN_MESHES_DIR,
    ALIGN_RESULTS_FILE,
    ALIGN_TABLE_FILE,
    Workspace,
    load_samples,
    read_index,
)
from surfgrasp.config.schema import AlignConfig
from surfgrasp.eval.alignment import (
    chamfer_seed,
    reconstruct_shape,
    shape_scores,
    summarise_repeats,
)
from surfgrasp.eval.chamfer import CHAMFER_DEFINITION
from surfgrasp.eval.table1 import table1_markdown
from surfgrasp.geometry.transforms import transform_points
from surfgrasp.models.config import ModelConfig
from surfgrasp.models.local_surface import new_model
from surfgrasp.tracking.recording import recorders, replay
from surfgrasp.tracking.trace import PALETTE, TRACE_POINTS_PER_SHAPE
from surfgrasp.training.config import TrainConfig
from surfgrasp.training.local_trainer import TrainResult, train_local_surface
from surfgrasp.training.sampling import LocalSurfaceData, stack_padded
from surfgrasp.transfer.pool import map_jobs

log = logging.getLogger(__name__)

# Trace layout: (category, repetition) scenes this far apart [unit-sphere units].
TRACE_SPACING = 3.0


@dataclass
class AlignSet:
    """One category's shapes under one seed's perturbations, the anchor first."""

    category: str
    names: list[str]
    T_D_N: np.ndarray  # (S, 4, 4) perturbation of each shape (anchor: identity)
    meshes_N: list[trimesh.Trimesh]  # ground truth in canonical pose, unit-sphere units
    data: LocalSurfaceData  # SDF samples in D, unit-sphere units


def category_names(ws: Workspace, family: str, count: int) -> list[str]:
    """The first ``count`` objects of ``family`` in data/meshes/index.json that stage `sample`
    sampled (``data.sdf.splits``: train, then val; never test).

    A family with fewer objects uses all of them (logged; metrics record the count); one
    with fewer than two (an anchor and one perturbed shape) is an error.
    """
    names = [e["name"] for e in read_index(ws) if e["family"] == family and ws.sdf_file(e["name"]).is_file()]
    if len(names) < 2:
        raise ValueError(
            f"align: family {family!r} has {len(names)} objects with SDF samples in {ws.sdf_dir}, "
            f"needs at least 2 (raise data.prepare.counts.{family} for a sampled split, data.sdf.splits)"
        )
    if len(names) < count:
        log.warning(
            "align: family %r has %d objects, fewer than shapes_per_category = %d; using all",
            family,
            len(names),
            count,
        )
    return names[:count]


def random_perturbations(n: int, max_angle: float, max_trans: float, rng: np.random.Generator) -> np.ndarray:
    """(n, 4, 4) rigid T_D_N: uniform random axis, angle U(0, max_angle) [rad], translation of
    uniform random direction and length U(0, max_trans); the first (the anchor) is the identity."""
    T = np.tile(np.eye(4), (n, 1, 1))
    for i in range(1, n):
        axis, direction = rng.normal(size=3), rng.normal(size=3)
        angle, length = rng.uniform(0.0, max_angle), rng.uniform(0.0, max_trans)
        T[i, :3, :3] = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
        T[i, :3, 3] = direction / np.linalg.norm(direction) * length
    return T


def norm_radius(samples) -> float:
    """The stored unit-sphere radius [m] (saved as a 0-d or 1-element array)."""
    return float(np.asarray(samples.norm_scale).reshape(-1)[0])


def perturbed_samples(
    ws: Workspace, name: str, T_D_N: np.ndarray, cap: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points (n, 3) in D, sdf (n,), on_surface (n,)) of one object, unit-sphere units.

    A rigid motion keeps signed distances, so only the normalisation rescales them.
    """
    s = load_samples(ws, name)
    scale = norm_radius(s)
    points = (np.concatenate([s.points, s.surface_points]).astype(np.float64) - s.norm_center) / scale
    sdf = np.concatenate([s.sdf, np.zeros(len(s.surface_points), np.float32)]) / scale
    on_surface = np.concatenate([np.zeros(len(s.points), bool), np.ones(len(s.surface_points), bool)])
    keep = np.arange(len(sdf))
    if len(keep) > cap:
        keep = np.sort(rng.choice(keep, size=cap, replace=False))
    return (
        transform_points(T_D_N, points[keep]).astype(np.float32),
        sdf[keep].astype(np.float32),
        on_surface[keep],
    )


def canonical_mesh(ws: Workspace, name: str) -> trimesh.Trimesh:
    """The object's ground-truth mesh in N (canonical pose, unit sphere) via its stored normalisation."""
    s = load_samples(ws, name)
    mesh = trimesh.load(ws.mesh_file(name), force="mesh", process=False)
    return trimesh.Trimesh((mesh.vertices - s.norm_center) / norm_radius(s), mesh.faces, process=False)


def run_rng(seed: int, category: str, repeat: int) -> np.random.Generator:
    return np.random.default_rng([seed, repeat, zlib.crc32(category.encode())])


def build_align_set(ws: Workspace, category: str, cfg: AlignConfig, repeat: int) -> AlignSet:
    """Load, normalise and perturb one category's shapes for repetition ``repeat``."""
    names = category_names(ws, category, cfg.shapes_per_category)
    rng = run_rng(cfg.seed, category, repeat)
    T_D_N = random_perturbations(len(names), np.deg2rad(cfg.max_angle_deg), cfg.max_translation, rng)
    parts = [perturbed_samples(ws, n, T, cfg.max_samples_per_shape, rng) for n, T in zip(names, T_D_N)]
    return AlignSet(category, names, T_D_N, [canonical_mesh(ws, n) for n in names], stack_padded(parts))


def check_sphere(cfg: AlignConfig) -> None:
    """The sphere must hold every perturbed, normalised object: here it is not a local cut."""
    need = 1.0 + cfg.max_translation
    if cfg.loop.sphere_radius < need:
        raise ValueError(
            f"align.loop.sphere_radius = {cfg.loop.sphere_radius} would cut objects: a perturbed "
            f"unit-sphere object reaches {need} (1 + align.max_translation)"
        )


def loop_config(cfg: AlignConfig) -> TrainConfig:
    """The experiment's loop with the anchor pinned (shape 0) and the snapshot period set."""
    every = max(1, cfg.loop.total_steps // max(1, cfg.snapshots))
    return replace(cfg.loop, anchor=0, snapshot_every=every)


def train_alignment(
    aset: AlignSet, cfg: AlignConfig, model_cfg: ModelConfig, repeat: int, monitor, device: str = "cpu"
) -> tuple[torch.nn.Module, TrainResult]:
    """Train one model on one category's perturbed shapes; returns (model on CPU, result)."""
    model, gen = new_model(model_cfg, int(run_rng(cfg.seed, aset.category, repeat).integers(2**31)))
    result = train_local_surface(
        model,
        aset.data,
        loop_config(cfg),
        gen,
        device=device,
        on_step=monitor.on_step,
        on_snapshot=monitor.on_snapshot,
    )
    return model.cpu(), result


class AlignMonitor:
    """Training hooks of one (category, repetition): loss curves to MLflow, aligned clouds to the trace."""

    def __init__(self, aset: AlignSet, key: str, run, trace, log_every: int):
        """``key`` ("<category>/seed<k>") prefixes MLflow keys and names the trace entity."""
        self.aset, self.prefix, self.run, self.trace, self.log_every = aset, key, run, trace, log_every
        self.entity = f"world/align/{key}"

    def on_step(self, step: int, metrics: dict[str, float]) -> None:
        if step % self.log_every == 0:
            self.run.log_metrics({f"{self.prefix}/train/{k}": v for k, v in metrics.items()}, step=step)

    def on_snapshot(self, step: int, model, codes) -> None:
        with torch.no_grad():
            H = codes.refine.H().cpu().double().numpy()
        errors = pose_errors(H, self.aset.T_D_N)[1:]
        self.run.log_metrics(
            {
                f"{self.prefix}/align/rot_err_mean_deg": float(errors[:, 0].mean()),
                f"{self.prefix}/align/trans_err_mean": float(errors[:, 1].mean()),
            },
            step=step,
        )
        self.trace.step(step)
        for i, name in enumerate(self.aset.names):
            self.trace.points(
                f"{self.entity}/aligned/{name}",
                transform_points(H[i], surface_cloud(self.aset, i)),
                shape_colors(i, TRACE_POINTS_PER_SHAPE),
                radius=0.006,
            )


def surface_cloud(aset: AlignSet, i: int) -> np.ndarray:
    """Up to TRACE_POINTS_PER_SHAPE on-surface samples (n, 3) of shape i, in D."""
    d = aset.data
    surf = (d.on_surface[i] & d.valid[i]).numpy()
    return d.points[i].numpy()[surf][:TRACE_POINTS_PER_SHAPE].astype(np.float64)


def shape_colors(i: int, n: int) -> np.ndarray:
    return np.repeat(PALETTE[i % len(PALETTE)][None], n, axis=0)


def pose_errors(H_A_D: np.ndarray, T_D_N: np.ndarray) -> np.ndarray:
    """(S, 3): rotation error [deg], centre error [unit-sphere units], tilt error [deg].

    ``E = H T_D_N`` maps the canonical frame into A and is the identity when the
    perturbation is undone. Rotation error: the angle of E; centre error: where N's origin
    (the object's normalisation centre) lands, |E t|; tilt error: the angle between E's
    image of +z and +z, which stays meaningful for objects symmetric about their axis
    (bowls, bottles), whose spin about z is not observable.
    """
    E = H_A_D @ T_D_N
    cos = np.clip((np.trace(E[:, :3, :3], axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    tilt = np.clip(E[:, 2, 2], -1.0, 1.0)
    return np.stack(
        [np.degrees(np.arccos(cos)), np.linalg.norm(E[:, :3, 3], axis=1), np.degrees(np.arccos(tilt))], 1
    )


def evaluate_set(
    model, result: TrainResult, aset: AlignSet, cfg: AlignConfig, repeat: int
) -> tuple[list[dict], list[trimesh.Trimesh]]:
    """Per-shape rows (Chamfer x 1e-3, pose errors, perturbation size) and reconstructions in A."""
    H = result.H.double().numpy()
    errors = pose_errors(H, aset.T_D_N)
    initial = pose_errors(np.tile(np.eye(4), (len(aset.names), 1, 1)), aset.T_D_N)
    rows, meshes = [], []
    for i, name in enumerate(aset.names):
        mesh = reconstruct_shape(
            model, result.shape_codes[i], cfg.recon_radius, cfg.grid_half_extent, cfg.grid_resolution
        )
        scores = shape_scores(
            mesh, aset.meshes_N[i], aset.T_D_N[i], cfg.chamfer_points, chamfer_seed(cfg.seed, name, repeat)
        )
        rows.append(
            {
                "name": name,
                **scores,
                "rot_err_deg": errors[i, 0],
                "trans_err": errors[i, 1],
                "tilt_err_deg": errors[i, 2],
                "perturb_angle_deg": initial[i, 0],
                "perturb_trans": initial[i, 1],
                "H_A_D": H[i].tolist(),
                "T_D_N": aset.T_D_N[i].tolist(),
            }
        )
        meshes.append(mesh)
    return [{k: float(v) if isinstance(v, np.floating) else v for k, v in r.items()} for r in rows], meshes


def trace_inputs(trace, aset: AlignSet, key: str) -> None:
    """The perturbed input shapes (surface samples in D), static, one colour per shape."""
    for i, name in enumerate(aset.names):
        cloud = surface_cloud(aset, i)
        trace.points(
            f"world/align/{key}/perturbed/{name}",
            cloud,
            shape_colors(i, len(cloud)),
            radius=0.006,
            static=True,
        )


def trace_reconstructions(trace, aset: AlignSet, key: str, meshes: list[trimesh.Trimesh]) -> None:
    for i, (name, mesh) in enumerate(zip(aset.names, meshes)):
        if len(mesh.faces):
            trace.mesh(
                f"world/align/{key}/reconstructed/{name}",
                mesh.vertices,
                mesh.faces,
                color=tuple(int(c) for c in PALETTE[i % len(PALETTE)]),
            )


def place_in_trace(trace, category_index: int, repeat: int, key: str) -> None:
    """Lay each (category, repetition) out on a grid so their unit-sphere scenes do not overlap."""
    T = np.eye(4)
    T[0, 3], T[1, 3] = TRACE_SPACING * category_index, TRACE_SPACING * repeat
    trace.pose(f"world/align/{key}", T, static=True)


def align_category(
    category: str,
    repeat: int,
    cfg: AlignConfig,
    model_cfg: ModelConfig,
    ws: Workspace,
    run,
    trace,
    device: str = "cpu",
) -> tuple[list[dict], list[trimesh.Trimesh], float]:
    """One repetition of one category: build, train, evaluate, trace. Returns (rows, meshes, train s)."""
    key = f"{category}/seed{repeat}"
    aset = build_align_set(ws, category, cfg, repeat)
    log.info("align %s: %d shapes, %d samples each (padded)", key, len(aset.names), aset.data.sdf.shape[1])
    place_in_trace(trace, cfg.categories.index(category), repeat, key)
    trace_inputs(trace, aset, key)
    model, result = train_alignment(
        aset, cfg, model_cfg, repeat, AlignMonitor(aset, key, run, trace, cfg.log_every), device
    )
    rows, meshes = evaluate_set(model, result, aset, cfg, repeat)
    trace_reconstructions(trace, aset, key, meshes)
    run.log_metrics(
        {
            f"{key}/recon_chamfer_mean": float(np.nanmean([r["recon_chamfer"] for r in rows[1:]])),
            f"{key}/perturbed_chamfer_mean": float(np.mean([r["perturbed_chamfer"] for r in rows[1:]])),
            f"{key}/final_sdf_l1": result.metrics.get("sdf_l1", float("nan")),
        }
    )
    return rows, meshes, result.wall_time_s


def _align_job(ws: Workspace, job: tuple) -> tuple:
    """A worker's (category, repetition): rows, meshes, train seconds and the recorded MLflow
    and trace calls, replayed by the parent (surfgrasp/tracking/recording.py)."""
    category, repeat, cfg, model_cfg, device = job
    run, trace, calls = recorders()
    threads = torch.get_num_threads()
    if cfg.torch_threads > 0:  # in a worker and in-process alike: the result depends on it
        torch.set_num_threads(cfg.torch_threads)
    try:
        rows, meshes, seconds = align_category(category, repeat, cfg, model_cfg, ws, run, trace, device)
    finally:
        torch.set_num_threads(threads)
    return rows, meshes, seconds, calls


def run_align(
    cfg: AlignConfig, model_cfg: ModelConfig, ws: Workspace, run, trace, device: str = "cpu"
) -> dict:
    """The whole experiment; writes artifacts/align/ and returns metrics/align.json's content.

    The (category, repetition) trainings are independent and seeded on their own: they run on
    ``cfg.processes`` workers with ``cfg.torch_threads`` each, and their results do not
    depend on the number of workers."""
    check_sphere(cfg)
    metrics, results = {}, {}
    jobs = [(c, r, cfg, model_cfg, device) for c in cfg.categories for r in range(cfg.repeats)]
    log.info("align: %d trainings on %d processes", len(jobs), min(cfg.processes, len(jobs)))
    started = time.perf_counter()
    done = map_jobs(_align_job, jobs, Workspace, ws.root, cfg.processes, cfg.torch_threads or 1)
    wall = time.perf_counter() - started
    with io.atomic_dir(ws.align_dir) as out:
        for category in cfg.categories:
            per_repeat, train_s = [], 0.0
            for (c, repeat, *_), (rows, meshes, seconds, calls) in zip(jobs, done):
                if c != category:
                    continue
                replay(calls, run=run, trace=trace)
                per_repeat.append(rows)
                train_s += seconds
                if repeat == 0:
                    save_meshes(out / ALIGN_MESHES_DIR / category, rows, meshes, cfg.saved_meshes)
            results[category] = per_repeat
            metrics[category] = {
                **summarise_repeats(per_repeat),
                "shapes": len(per_repeat[0]),
                "repeats": cfg.repeats,
                "train_wall_s": train_s,
            }
        io.write_json(out / ALIGN_RESULTS_FILE, {"chamfer": CHAMFER_DEFINITION, "categories": results})
        io.write_text(out / ALIGN_TABLE_FILE, table1_markdown(metrics, cfg.shapes_per_category, cfg.repeats))
    return {
        **metrics,
        "chamfer_definition": CHAMFER_DEFINITION,
        "processes": cfg.processes,
        "trainings_wall_s": wall,
    }


def save_meshes(directory, rows: list[dict], meshes: list[trimesh.Trimesh], count: int) -> None:
    """The first ``count`` reconstructions as OBJ (frame A, unit-sphere units)."""
    directory.mkdir(parents=True, exist_ok=True)
    for row, mesh in list(zip(rows, meshes))[:count]:
        if len(mesh.faces):
            mesh.export(directory / f"{row['name']}.obj")
