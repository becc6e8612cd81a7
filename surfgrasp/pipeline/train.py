"""Stage `train`: learn one self-aligning local-surface model per surface (docs/method.md#training),
each in its own process (stages/train.py).

Frames: the anchor's demonstrated grasp defines the demonstration frame D (``T_O_D`` =
the anchor's ``T_obj_grasp``); every training object's samples are expressed in D by that
same pose (or by its own expert grasp when ``pre_aligned``). The trainer learns per shape
``H_i = T_A_D`` (model units). The anchor's H is the identity, so A = D and ``T_A_G`` is
the identity; a training object's transferred grasp is ``T_O_G = T_O_D inv(H_i) T_A_G``.
With ``place_by_size`` (objects from espresso cups to pitchers) each object's ``T_O_D`` is
the demo frame carried to its size (:func:`size_placements`) and its scale code starts at
1 / size, so that the self-alignment starts where transfer's candidates would.
"""

from __future__ import annotations

import logging
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from surfgrasp import io
from surfgrasp.artifacts import (
    Workspace,
    load_samples,
    read_grasp,
    read_index,
    write_demo,
    write_training_grasps,
)
from surfgrasp.config.schema import SurfaceSpec
from surfgrasp.geometry.grasp import grasp_errors, rigid_part, units_to_metres
from surfgrasp.geometry.transforms import invert_T, transform_points
from surfgrasp.models.config import ModelConfig
from surfgrasp.models.io import save_model
from surfgrasp.models.local_surface import LatentCodes, LocalSurfaceModel, new_model
from surfgrasp.tracking.trace import PALETTE, TRACE_POINTS_PER_SHAPE
from surfgrasp.training.checkpoint import guard_checkpoints
from surfgrasp.training.local_trainer import TrainResult, train_local_surface
from surfgrasp.training.sampling import LocalSurfaceData, stack_padded
from surfgrasp.transfer.candidates import demo_offset, relative_size
from surfgrasp.transfer.cloud import CloudFeatures, cloud_features

log = logging.getLogger(__name__)


@dataclass
class TrainingSet:
    """Training objects of one surface, the anchor first, with their frames and samples."""

    names: list[str]
    T_O_D: np.ndarray  # (S, 4, 4): each object's samples are expressed in D by this pose
    expert: np.ndarray  # (S, 4, 4): each object's expert grasp of this surface, T_O_G
    opening_m: float  # the demonstrated gripper opening
    data_m: LocalSurfaceData  # samples in D, metres
    size: np.ndarray  # (S,) each object's size relative to the anchor's (ones unless place_by_size)


def training_names(ws: Workspace, spec: SurfaceSpec) -> list[str]:
    """Train-split objects of the spec's families, the anchor first."""
    names = [e["name"] for e in read_index(ws) if e["split"] == "train" and e["family"] in spec.families]
    if spec.anchor not in names:
        raise ValueError(
            f"anchor {spec.anchor!r} is not a train object of families {spec.families} "
            f"(data/meshes/index.json has {len(names)} such objects)"
        )
    return [spec.anchor] + [n for n in names if n != spec.anchor]


def local_samples(
    ws: Workspace, name: str, T_D_O: np.ndarray, keep_m: float, cap: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points (n, 3) in D, sdf (n,), on_surface (n,)) of one object within ``keep_m`` of D."""
    s = load_samples(ws, name)
    points = np.concatenate([s.points, s.surface_points]).astype(np.float64)
    sdf = np.concatenate([s.sdf, np.zeros(len(s.surface_points), np.float32)])
    on_surface = np.concatenate([np.zeros(len(s.points), bool), np.ones(len(s.surface_points), bool)])
    points_D = transform_points(T_D_O, points)
    keep = np.flatnonzero(np.linalg.norm(points_D, axis=1) <= keep_m)
    if len(keep) == 0:
        raise ValueError(f"{ws.sdf_file(name)}: no samples within {keep_m} m of the demonstration frame")
    if len(keep) > cap:
        keep = np.sort(rng.choice(keep, size=cap, replace=False))
    return points_D[keep].astype(np.float32), sdf[keep], on_surface[keep]


def size_placements(T_demo: np.ndarray, features: list[CloudFeatures]) -> tuple[np.ndarray, np.ndarray]:
    """(T_O_D (S, 4, 4), size (S,)) of ``place_by_size``: the demo frame (in the anchor's O)
    put on each object as a yaw-0 ring candidate is put on a cloud (transfer/candidates.py):
    its horizontal offset from the centroid scaled by the radial size ratio, its height above
    the bottom by the height ratio; ``size`` is cbrt(radial^2 x height), the isotropic ratio
    of ``transfer.fit.scale_prior: measured``. ``features[0]`` is the anchor's."""
    offset, height = demo_offset(T_demo, features[0])
    poses, sizes = [], []
    for f in features:
        r, h = relative_size(f, features[0])
        T = np.asarray(T_demo, np.float64).copy()
        T[:2, 3] = f.centroid_xy + offset * r
        T[2, 3] = f.bottom_z + height * h
        poses.append(T)
        sizes.append((r * r * h) ** (1.0 / 3.0))
    return np.stack(poses), np.asarray(sizes)


def object_features(ws: Workspace, name: str, quantile: float) -> CloudFeatures:
    """Size features of a training object from its SDF file's surface samples (frame O)."""
    return cloud_features(np.asarray(load_samples(ws, name).surface_points, np.float64), quantile)


def build_training_set(ws: Workspace, surface: str, spec: SurfaceSpec, seed: int) -> TrainingSet:
    names = training_names(ws, spec)
    experts = [read_grasp(ws, n, surface) for n in names]
    demo = (
        np.asarray(spec.T_obj_grasp, dtype=np.float64)
        if spec.T_obj_grasp is not None
        else experts[0].T_obj_grasp
    )
    if demo.shape != (4, 4):
        raise ValueError(f"train.surfaces.{surface}.T_obj_grasp must be 4x4, got shape {demo.shape}")
    size = np.ones(len(names))
    if spec.pre_aligned:
        T_O_D = np.stack([g.T_obj_grasp for g in experts])
    elif spec.place_by_size:
        T_O_D, size = size_placements(demo, [object_features(ws, n, spec.size_quantile) for n in names])
    else:
        T_O_D = np.stack([demo] * len(names))
    rng = np.random.default_rng([seed, zlib.crc32(surface.encode())])
    keep_m = spec.keep_radius_factor * spec.sphere_radius_m
    parts = [
        local_samples(ws, n, invert_T(T), keep_m * s, spec.max_samples_per_shape, rng)
        for n, T, s in zip(names, T_O_D, size)
    ]
    return TrainingSet(
        names,
        T_O_D,
        np.stack([g.T_obj_grasp for g in experts]),
        experts[0].opening_m,
        stack_padded(parts),
        size,
    )


def transferred_grasps(H_units: np.ndarray, T_O_D: np.ndarray, metres_per_unit: float) -> np.ndarray:
    """(S, 4, 4) grasps T_O_G = T_O_D inv(H_i) T_A_G, with T_A_G = I (the anchor's H is I)."""
    out = []
    for H, T in zip(H_units, T_O_D):
        T_D_A = np.linalg.inv(units_to_metres(H, metres_per_unit))
        out.append(T @ rigid_part(T_D_A))
    return np.stack(out)


def grasp_error_stats(T_est: np.ndarray, T_true: np.ndarray, skip_first: bool = True) -> dict[str, float]:
    """Median position [cm] and orientation [deg] errors; the anchor (first) is skipped."""
    errs = np.array([grasp_errors(a, b) for a, b in zip(T_est, T_true)])
    if skip_first and len(errs) > 1:
        errs = errs[1:]
    return {
        "grasp_pos_err_median_cm": float(np.median(errs[:, 0]) * 100.0),
        "grasp_rot_err_median_deg": float(np.degrees(np.median(errs[:, 1]))),
    }


def save_surface_model(
    out,
    surface: str,
    spec: SurfaceSpec,
    tset: TrainingSet,
    model: LocalSurfaceModel,
    codes: LatentCodes,
    result: TrainResult,
    metres_per_unit: float,
) -> np.ndarray:
    """Write weights, codes, the demonstration and the transferred training grasps into ``out``."""
    save_model(out, model, codes)
    grasps = transferred_grasps(result.H.numpy(), tset.T_O_D, metres_per_unit)
    write_demo(
        out,
        {
            "surface": surface,
            "anchor": tset.names[0],
            "T_obj_demo": tset.T_O_D[0].tolist(),  # T_O_D of the anchor: the demonstrated grasp
            "T_A_G": np.eye(4).tolist(),
            "opening_m": tset.opening_m,
            "metres_per_unit": metres_per_unit,
            "sphere_radius_units": spec.loop.sphere_radius,
            "pre_aligned": spec.pre_aligned,
        },
    )
    rows = []
    for i, name in enumerate(tset.names):
        pos, rot = grasp_errors(grasps[i], tset.expert[i])
        rows.append(
            {
                "name": name,
                "T_obj_grasp": grasps[i].tolist(),
                "T_obj_expert": tset.expert[i].tolist(),
                "H_A_D_units": result.H[i].tolist(),
                "size": float(tset.size[i]),  # relative to the anchor's (place_by_size; else 1)
                "pos_err_cm": pos * 100,
                "rot_err_deg": float(np.degrees(rot)),
            }
        )
    write_training_grasps(out, rows)
    return grasps


class TrainingMonitor:
    """Training hooks: loss curves to MLflow, aligned surfaces and grasps to the trace."""

    def __init__(
        self, tset: TrainingSet, run, trace, log_every: int, metres_per_unit: float, radius_units: float
    ):
        self.tset, self.run, self.trace = tset, run, trace
        self.log_every, self.mpu, self.radius = log_every, metres_per_unit, radius_units
        self.history: list[dict[str, float]] = []

    def on_step(self, step: int, metrics: dict[str, float]) -> None:
        if step % self.log_every == 0:
            self.run.log_metrics({f"train/{k}": v for k, v in metrics.items()}, step=step)

    def on_snapshot(self, step: int, model: LocalSurfaceModel, codes: LatentCodes) -> None:
        with torch.no_grad():
            H = codes.refine.H().cpu().numpy()
        grasps = transferred_grasps(H, self.tset.T_O_D, self.mpu)
        stats = grasp_error_stats(grasps, self.tset.expert)
        self.history.append({"step": step, **stats})
        self.run.log_metrics({f"align/{k}": v for k, v in stats.items()}, step=step)
        self.trace.step(step)
        self.trace.scalar("metrics/grasp_pos_err_median_cm", stats["grasp_pos_err_median_cm"])
        self._trace_aligned(H)

    def _trace_aligned(self, H: np.ndarray) -> None:
        data = self.tset.data_m
        for i, name in enumerate(self.tset.names):
            surf = (data.on_surface[i] & data.valid[i]).numpy()
            pts_D = data.points[i].numpy()[surf][:TRACE_POINTS_PER_SHAPE] / self.mpu
            pts_A = transform_points(H[i], pts_D)
            inside = np.linalg.norm(pts_A, axis=1) <= self.radius
            color = np.repeat(PALETTE[i % len(PALETTE)][None], int(inside.sum()), axis=0)
            self.trace.points(f"world/aligned/{name}/samples", pts_A[inside] * self.mpu, color, radius=0.0006)


def train_surface(
    surface: str,
    spec: SurfaceSpec,
    model_cfg: ModelConfig,
    seed: int,
    ws: Workspace,
    run,
    trace,
    snapshots: int,
    log_every: int,
    device: str = "cpu",
    out_dir: Path | None = None,
    checkpoint_dir: Path | None = None,
    label: str = "",
) -> dict:
    """Train one surface model end to end; returns the metrics of metrics/train_<surface>.json.
    ``out_dir``, ``checkpoint_dir``: default ``ws.model_dir(surface)``, ``ws.checkpoint_dir(surface)``."""
    out_dir = out_dir or ws.model_dir(surface)
    checkpoint_dir = checkpoint_dir or ws.checkpoint_dir(surface)
    tset = build_training_set(ws, surface, spec, seed)
    metres_per_unit = spec.sphere_radius_m / spec.loop.sphere_radius
    data = tset.data_m.scaled(1.0 / metres_per_unit)
    log.info("train %s: %d objects, %d samples each (padded)", surface, data.n_shapes, data.sdf.shape[1])
    loop = spec.loop
    snapshot_every = max(1, loop.total_steps // max(1, snapshots))
    loop = replace(loop, snapshot_every=snapshot_every, anchor=0)
    model, gen = new_model(model_cfg, seed)
    identity = [spec, model_cfg, seed, tset.names, data.points.sum().item()]
    guard_checkpoints(checkpoint_dir, identity)
    monitor = TrainingMonitor(tset, run, trace, log_every, metres_per_unit, loop.sphere_radius)
    trace_demo(trace, tset)
    result = train_local_surface(
        model,
        data,
        loop,
        gen,
        device=device,
        checkpoint_dir=checkpoint_dir,
        resume=True,
        on_step=monitor.on_step,
        on_snapshot=monitor.on_snapshot,
        state={"alignment_history": monitor.history},
        label=label or f"train {surface}",
        init_scale=torch.as_tensor(1.0 / tset.size, dtype=torch.float32) if spec.place_by_size else None,
    )
    model.cpu()
    with io.atomic_dir(out_dir) as out:
        grasps = save_surface_model(
            out, surface, spec, tset, model, result.codes.cpu(), result, metres_per_unit
        )
    stats = grasp_error_stats(grasps, tset.expert)
    trace_grasps(trace, ws, tset, grasps)
    return {
        **stats,
        "final_sdf_loss": float(result.metrics.get("sdf_l1", float("nan"))),
        "final_loss": float(result.metrics.get("loss", float("nan"))),
        "objects": len(tset.names),
        "object_size_min": float(tset.size.min()),  # relative to the anchor's (place_by_size)
        "object_size_max": float(tset.size.max()),
        "steps": result.steps,
        "train_wall_s": result.wall_time_s,  # the whole training's, resumed runs summed
        "resumed_at": result.resumed_at,
        "alignment_history": monitor.history,
    }


def trace_demo(trace, tset: TrainingSet) -> None:
    trace.frame("world/aligned/demonstration", np.eye(4), length=0.03, static=True, label="D = A")


def trace_grasps(trace, ws: Workspace, tset: TrainingSet, grasps: np.ndarray) -> None:
    """Each training object with its transferred (and expert) grasp, laid out on a row."""
    import trimesh

    for i, (name, T_est, T_true) in enumerate(zip(tset.names, grasps, tset.expert)):
        T_W_O = np.eye(4)
        T_W_O[0, 3] = 0.25 * (i + 1)
        mesh = trimesh.load(ws.mesh_file(name), force="mesh", process=False)
        trace.pose(f"world/objects/{name}", T_W_O, static=True)
        trace.mesh(f"world/objects/{name}/mesh", mesh.vertices, mesh.faces)
        trace.frame(f"world/objects/{name}/grasps/transferred", T_est, static=True, label="transferred")
        trace.frame(f"world/objects/{name}/grasps/expert", T_true, length=0.02, static=True, label="expert")


# -- the stages: one process per surface (surfgrasp/pipeline/parallel.py) -------------------


def _train_piece(surface: str, ablation: bool) -> None:
    """One surface of stage `train` (or `train_ablation`) in its own session: MLflow run,
    trace and metrics file ``<stage>_<surface>``; the ablation trains with
    ``ablation.hyper_mode`` into artifacts/ablation_models/<surface>/."""
    from surfgrasp.pipeline.session import stage_session

    stage = "train_ablation" if ablation else "train"
    keys = ["device", "model", *(["ablation"] if ablation else []), "train.seed"]
    keys += [f"train.surfaces.{surface}", "train.snapshots", "train.log_every", "train.torch_threads"]
    with stage_session(f"{stage}_{surface}", keys, dvc_stage=stage) as s:
        t, model_cfg, dirs = s.cfg.train, s.cfg.model, {}
        if t.torch_threads:
            torch.set_num_threads(t.torch_threads)
        if ablation:
            model_cfg = replace(model_cfg, hyper=replace(model_cfg.hyper, mode=s.cfg.ablation.hyper_mode))
            dirs = {
                "out_dir": s.ws.ablation_model_dir(surface),
                "checkpoint_dir": s.ws.ablation_checkpoint_dir(surface),
            }
        metrics = train_surface(
            surface,
            getattr(t.surfaces, surface),
            model_cfg,
            t.seed,
            s.ws,
            s.run,
            s.trace,
            t.snapshots,
            t.log_every,
            s.cfg.device,
            label=f"{stage} {surface}",
            **dirs,
        )
        s.finish(metrics)


def train_piece(surface: str) -> None:
    """Stage `train`, one surface -> artifacts/models/<surface>/."""
    _train_piece(surface, ablation=False)


def train_ablation_piece(surface: str) -> None:
    """Stage `train_ablation`, one surface -> artifacts/ablation_models/<surface>/."""
    _train_piece(surface, ablation=True)
