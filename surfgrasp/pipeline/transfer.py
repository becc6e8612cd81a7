"""Stage `transfer`: grasps on the scanned test objects, per Table 3 row, yaw and method.

Methods on every scan (each test object at ``sim.scan_yaws`` yaws): ``ours`` (batched
candidate fitting with the settings chosen on val, artifacts/tune/choices.json), ``naive``
(the demo grasp reused in a yaw-0 frame at the cloud's centroid); ``nocs_<e>deg``
(unit-cube normalisation given the canonical yaw with error e) on each object's first
``transfer.nocs.scan_yaws`` yaws (default 1: n = objects per column). Ablations on the first
yaw of each object: ``ours-ring`` (the ring and ``transfer.fit`` for every row, none of
the val choices), ``candidates-only`` (the chosen candidates, unfitted; ablations.py) and,
on ``ablation.rows``, ``ours-<ablation.hyper_mode>`` (ours with the model of stage
train_ablation, trained with that Hyper-Net mode), and ``ours-ideal-sensing`` (ours on the
same yaw's scan sensed ideally: the simulator's mask, exact depth). On ``ndf.transfer.rows``,
``ndf`` / ``ndf-cad``: Neural Descriptor Fields on the scan / on mesh points at the
true pose (transfer/ndf_runner.py; the model is loaded once per worker), on each object's
first ``ndf.transfer.scan_yaws`` yaws. On rows with ``expert: true`` (the real development
set's), ``expert``: each object's annotated grasp at the scanned pose, the row's upper bound.
Output artifacts/transfer/grasps.json (README: format).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np
import torch

from surfgrasp.artifacts import (
    GraspSpec,
    ScanRecord,
    Workspace,
    load_scan,
    read_grasp,
    read_index,
    write_grasps,
)
from surfgrasp.config.schema import Config
from surfgrasp.geometry.transforms import yaw_of
from surfgrasp.ndf.config import NdfTransferConfig
from surfgrasp.tracking.trace import TRACE_SPACING_M
from surfgrasp.transfer.ablations import transfer_candidates_only
from surfgrasp.transfer.baselines import (
    NocsRepresentative,
    nocs_representatives,
    transfer_naive,
    transfer_nocs,
)
from surfgrasp.transfer.choices import chosen_config, read_choices, ring_config
from surfgrasp.transfer.config import NocsConfig, TransferConfig
from surfgrasp.transfer.ndf_runner import NdfRunner
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.ours import OursRequest, transfer_ours_many
from surfgrasp.transfer.pool import SnapshotRecorder, map_batches
from surfgrasp.transfer.result import GraspResult, pregrasp
from surfgrasp.transfer.rows import fit_seed, load_models, row_objects
from surfgrasp.transfer.surface_model import (
    SurfaceModel,
)
from surfgrasp.transfer.tracing import FitTracer, model_surface_points

log = logging.getLogger(__name__)

ABLATION_YAWS = 1  # ablations run on each object's first yaw only (the issue: one yaw is enough)
# ours, as chosen on val, on the scan of the same yaw sensed ideally: the simulator's mask and
# exact depth (stage scan's ideal_sensing), what the evaluation gave before sensing got real
IDEAL_METHOD = "ours-ideal-sensing"
TRACED_PER_ROW = 4  # objects per row whose fits go into the trace (all 200 would make it ~100 MB)


def baseline_methods(
    sm: SurfaceModel,
    rec: ScanRecord,
    cfg: TransferConfig,
    offset_m: float,
    nocs_rep: NocsRepresentative,
    nocs: bool = True,
) -> list[GraspResult]:
    """Naive and (where ``nocs``) NOCS from the object type's representative at every
    configured yaw error, on one scan, each opened by its rule (transfer/opening.py)."""
    cloud = rec.scan.points.astype(np.float64)
    yaw = yaw_of(rec.scan.T_W_O)
    baselines = [transfer_naive(sm, cloud, offset_m)]
    if nocs:
        baselines += [transfer_nocs(nocs_rep, cloud, yaw, e, offset_m) for e in cfg.nocs.yaw_errors_deg]
    return [with_cloud_opening(r, cloud, cfg.opening, cfg.max_opening_m) for r in baselines]


@dataclass(frozen=True)
class TransferJob:
    """One scan of one row's object: everything a worker needs (picklable)."""

    row: str
    name: str
    yaw_index: int
    surface: str
    scan_file: str
    chosen: TransferConfig  # the val choices applied
    base: TransferConfig  # transfer as configured (ablation ours-ring)
    seed: int
    offset_m: float
    ablate: bool  # also the ablations (first yaw)
    trace: bool  # record the fit's snapshots
    hyper_method: str = ""  # also ours with the train_ablation model under this method name ("": no)
    ideal_scan_file: str = ""  # also ours on this ideally sensed scan (IDEAL_METHOD; "": no)
    nocs_rep: NocsRepresentative | None = None  # the NOCS representative of the object's family
    ndf: bool = False  # also ndf and ndf-cad (a row of ndf.transfer.rows, with a trained NDF)
    expert: GraspSpec | None = None  # also the object's annotated grasp (a row with expert: true)


def load_state(
    root: Path,
    surfaces: tuple[str, ...],
    quantile: float,
    radii: tuple[tuple[str, float], ...],
    points: int,
    ablation_surfaces: tuple[str, ...] = (),
    ndf_cfg: NdfTransferConfig | None = None,
) -> dict:
    """Per worker: the surface models, their surface points inside each (surface, sphere
    radius) of ``radii`` that the jobs' chosen fits use, the train_ablation models and the NDF
    (``ndf_cfg``: the jobs run it)."""
    ws = Workspace(root)
    models = load_models(ws, set(surfaces), quantile)
    return {
        "ws": ws,
        "models": models,
        "abl_pts": {(s, r): model_surface_points(models[s], r, points) for s, r in radii},
        "hyper": load_models(ws, set(ablation_surfaces), quantile, ablation=True),
        "ndf": NdfRunner.load(ws, ndf_cfg) if ndf_cfg is not None else None,
    }


def ndf_methods(state: dict, sm: SurfaceModel, job: TransferJob, rec: ScanRecord) -> list[GraspResult]:
    """``ndf`` on the scan and ``ndf-cad`` on mesh points at the scan's true pose, opened by
    the same rule as every other method."""
    ndf: NdfRunner | None = state.get("ndf")
    if ndf is None or not ndf.available:
        return []
    cloud = rec.scan.points.astype(np.float64)
    results = ndf.transfer(state["ws"], sm, job.name, cloud, rec.scan.T_W_O, job.seed, job.offset_m)
    return [with_cloud_opening(r, cloud, job.chosen.opening, job.chosen.max_opening_m) for r in results]


def expert_result(grasp: GraspSpec, surface: str, T_W_O: np.ndarray, offset_m: float) -> GraspResult:
    """``expert``: the object's annotated grasp at the scanned pose (the pose a perfect
    transfer would find), with its annotated opening: the row's upper bound."""
    T_W_G = np.asarray(T_W_O, float) @ grasp.T_obj_grasp
    return GraspResult(
        "expert", surface, T_W_G, pregrasp(T_W_G, offset_m), grasp.opening_m, float("nan"), True, 0.0
    )


def run_jobs(state: dict, jobs: list[TransferJob]) -> list[tuple[list[GraspResult], SnapshotRecorder | None]]:
    """Every method on each scan (and the ablations where ``job.ablate``); ours and its
    variants of all the jobs fitted in batches of ``batch_objects`` (transfer_ours_many)."""
    if not jobs:
        return []
    recs = [load_scan(Path(j.scan_file)) for j in jobs]
    clouds = [r.scan.points.astype(np.float64) for r in recs]
    recorders = [SnapshotRecorder() if j.trace else None for j in jobs]
    batch = jobs[0].chosen.batch_objects
    every = max(1, jobs[0].chosen.fit.steps // max(1, jobs[0].chosen.trace_snapshots))

    def ours_of(
        picked: list[int], model, cfg_of, traced: bool = False, cloud_of=None
    ) -> dict[int, GraspResult]:
        """Ours with ``model(job)`` and ``cfg_of(job)`` on the jobs ``picked``, in batches,
        on each job's scan (``cloud_of(i)``: another cloud of it)."""
        if not picked:
            return {}
        requests = [
            OursRequest(
                model(jobs[i]),
                clouds[i] if cloud_of is None else cloud_of(i),
                cfg_of(jobs[i]),
                torch.Generator().manual_seed(jobs[i].seed),
                jobs[i].offset_m,
                recorders[i] if traced else None,
            )
            for i in picked
        ]
        done = transfer_ours_many(requests, snapshot_every=every if traced else 0, batch=batch)
        return {i: r for i, (r, _) in zip(picked, done)}

    ours = ours_of(
        list(range(len(jobs))), lambda j: state["models"][j.surface], lambda j: j.chosen, traced=True
    )
    # ours-ring: where val chose nothing else for ours on the row it is ours itself (the same
    # config and seed give the same fit), so it is not fitted twice
    ring = ours_of(
        [i for i, j in enumerate(jobs) if j.ablate and not same_for_ours(ring_config(j.base), j.chosen)],
        lambda j: state["models"][j.surface],
        lambda j: ring_config(j.base),
    )
    hyper = ours_of(
        [i for i, j in enumerate(jobs) if j.hyper_method and j.surface in state["hyper"]],
        lambda j: state["hyper"][j.surface],
        lambda j: j.chosen,
    )
    ideal_picked = [i for i, j in enumerate(jobs) if j.ideal_scan_file]
    ideal_clouds = {
        i: load_scan(Path(jobs[i].ideal_scan_file)).scan.points.astype(np.float64) for i in ideal_picked
    }
    ideal = ours_of(
        ideal_picked,
        lambda j: state["models"][j.surface],
        lambda j: j.chosen,
        cloud_of=ideal_clouds.__getitem__,
    )
    out = []
    for i, job in enumerate(jobs):
        sm, rec = state["models"][job.surface], recs[i]
        scan_yaws = job.chosen.nocs.scan_yaws
        nocs = scan_yaws == 0 or job.yaw_index < scan_yaws
        results = [ours[i]] + baseline_methods(sm, rec, job.chosen, job.offset_m, job.nocs_rep, nocs=nocs)
        if job.ablate:
            r = ring.get(i)
            if r is None:
                r = replace(ours[i], method="ours-ring", extra={**ours[i].extra, "same_as": "ours"})
            else:
                r.method = "ours-ring"
            cand = transfer_candidates_only(
                sm,
                clouds[i],
                job.chosen,
                state["abl_pts"][(job.surface, job.chosen.fit.sphere_radius)],
                job.offset_m,
            )
            results += [r, cand]
        if i in hyper:
            hyper[i].method = job.hyper_method
            results.append(hyper[i])
        if i in ideal:
            ideal[i].method = IDEAL_METHOD
            results.append(ideal[i])
        if job.ndf:
            results += ndf_methods(state, sm, job, rec)
        if job.expert is not None:
            results.append(expert_result(job.expert, job.surface, rec.scan.T_W_O, job.offset_m))
        out.append((results, recorders[i]))
    return out


def trace_object(trace, entity: str, rec: ScanRecord, results: list[GraspResult], i: int) -> None:
    offset = np.eye(4)
    offset[1, 3] = TRACE_SPACING_M * i
    trace.pose(entity, offset, static=True)
    trace.points(f"{entity}/cloud", rec.scan.points, radius=0.001, static=True)
    for r in results:
        if r.method in ("ours", "naive", "ndf"):
            trace.frame(f"{entity}/grasps/{r.method}", r.T_world_grasp, static=True, label=r.method)


def same_for_ours(a: TransferConfig, b: TransferConfig) -> bool:
    """Whether ours transfers identically under ``a`` and ``b``: they differ at most in what
    NOCS alone reads (``nocs``, ``opening.nocs_surfaces``, which val chooses for NOCS)."""

    def ours_part(c: TransferConfig) -> TransferConfig:
        return replace(c, nocs=NocsConfig(), opening=replace(c.opening, nocs_surfaces=[]))

    return ours_part(a) == ours_part(b)


def load_yaw(job: TransferJob) -> tuple[float, np.ndarray]:
    """(commanded yaw [rad], settled T_W_O) of a job's scan."""
    rec = load_scan(Path(job.scan_file))
    return rec.yaw, rec.scan.T_W_O


def grasp_record(
    row: str, name: str, yaw_index: int, pose: tuple[float, np.ndarray], seed: int, r: GraspResult
) -> dict:
    yaw, T_W_O = pose
    return {
        "row": row,
        "object": name,
        "yaw_index": yaw_index,
        "object_seed": seed,
        "yaw_rad": yaw,
        "T_world_object": T_W_O.tolist(),
        **r.to_json(),
    }


def timing_stats(records: list[dict]) -> dict:
    """Per row and method: mean and max wall time per object [s], and the acceptance rate."""
    out: dict = {}
    for g in records:
        out.setdefault(g["row"], {}).setdefault(g["method"], []).append((g["time_s"], g["accepted"]))
    return {
        row: {
            m: {
                "time_s_mean": float(np.mean([t for t, _ in v])),
                "time_s_max": float(np.max([t for t, _ in v])),
                "accepted_rate": float(np.mean([a for _, a in v])),
                "objects": len(v),
            }
            for m, v in methods.items()
        }
        for row, methods in out.items()
    }


def run_transfer(cfg: Config, ws: Workspace, trace) -> dict:
    """Every row's test objects at every scanned yaw through every method, with the val
    choices of artifacts/tune/choices.json -> artifacts/transfer/grasps.json."""
    tc, ab = cfg.transfer, cfg.ablation
    hyper_method = f"ours-{ab.hyper_mode}"
    index = read_index(ws)
    reps = nocs_representatives(ws, index, tc)
    choices = read_choices(ws.choices_file)
    surfaces = {r.surface for r in tc.rows.values()}
    models = load_models(ws, surfaces, tc.candidates.size_quantile)
    surf_pts = {
        s: model_surface_points(m, tc.fit.sphere_radius, tc.trace_surface_points) for s, m in models.items()
    }
    # NDF on its rows when stage train_ndf's model is there (else a warning, and no NDF)
    ndf_rows = set(cfg.ndf.transfer.rows) if NdfRunner.load(ws, cfg.ndf.transfer).available else set()
    ndf_yaws = cfg.ndf.transfer.scan_yaws
    jobs, skipped = [], []
    for row, spec in tc.rows.items():
        if spec.surface not in models:
            skipped.append(row)
            continue
        for i, e in enumerate(row_objects(index, spec)):
            chosen = chosen_config(tc, choices, row, spec.surface, e["grasp_location"])
            expert = (
                read_grasp(ws, e["name"], spec.surface)
                if spec.expert and spec.surface in e["grasps"]
                else None
            )
            for k in range(cfg.sim.scan_yaws):
                jobs.append(
                    TransferJob(
                        row,
                        e["name"],
                        k,
                        spec.surface,
                        str(ws.scan_file(e["name"], k)),
                        chosen,
                        tc,
                        fit_seed(tc.seed, row, e["name"], k),
                        cfg.sim.pregrasp_offset_m,
                        ablate=k < ABLATION_YAWS,
                        trace=k == 0 and i < TRACED_PER_ROW,
                        hyper_method=hyper_method if k < ABLATION_YAWS and row in ab.rows else "",
                        ideal_scan_file=str(ws.ideal_scan_file(e["name"])) if k < ABLATION_YAWS else "",
                        nocs_rep=reps[(e["family"], spec.surface)],
                        ndf=row in ndf_rows and (ndf_yaws == 0 or k < ndf_yaws),
                        expert=expert,
                    )
                )
    log.info("transfer: %d scans on %d processes", len(jobs), tc.processes)
    ablation_surfaces = tuple(sorted({tc.rows[r].surface for r in ab.rows if r in tc.rows}))
    loader = partial(
        load_state,
        surfaces=tuple(sorted(models)),
        quantile=tc.candidates.size_quantile,
        # candidates-only scores the model surface inside the sphere the chosen fit uses
        radii=tuple(sorted({(j.surface, j.chosen.fit.sphere_radius) for j in jobs if j.ablate})),
        points=tc.trace_surface_points,
        ablation_surfaces=ablation_surfaces,
        ndf_cfg=cfg.ndf.transfer if any(j.ndf for j in jobs) else None,
    )
    # a worker's batch: scans of one surface and fit setting (their ours fits share one optimisation)
    outputs = map_batches(
        run_jobs,
        jobs,
        loader,
        ws.root,
        tc.processes,
        tc.batch_objects,
        key=lambda j: (j.surface, repr(j.chosen.fit)),
    )
    records, drawn = [], {}
    for job, (results, recorder) in zip(jobs, outputs):
        entity = f"world/transfer/{job.row}/{job.name}"
        if recorder is not None:
            sm = models[job.surface]
            recorder.replay(partial(FitTracer, trace, entity, sm, surface_A_units=surf_pts[job.surface]))
            rec = load_scan(Path(job.scan_file))
            trace_object(trace, entity, rec, results, drawn.setdefault(job.row, 0))
            drawn[job.row] += 1
        pose = load_yaw(job)
        records += [grasp_record(job.row, job.name, job.yaw_index, pose, job.seed, r) for r in results]
    write_grasps(ws, records, choices.to_json())
    return {
        "rows": timing_stats(records),
        "skipped_rows": skipped,
        "grasps": len(records),
        "scans": len(jobs),
        "processes": tc.processes,
    }
