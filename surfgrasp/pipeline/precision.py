"""Stage `precision`: spatial precision and lift success of the handle grasp on the test
mugs (paper Table 2, docs/baselines.md).

Each mug's scan (stage `scan`) is turned about the vertical axis through its true origin
so that the mug stands at yaw 0 plus the perturbation (0, 10, ... 40 deg); the expert grasp
is turned with it. This rotates the cloud rather than rescanning: the views' coverage is
the scan's, the pose is exact. Methods (``transfer.precision.methods``, one entry of
``METHODS`` each):

- ``ours``: the paper's protocol. Candidates are drawn around the mug's expert grasp *at
  yaw 0* (se(3) perturbations of that frame, ``transfer.precision.candidates``) and stay
  there while the mug turns, so the fit has to pull them onto the turned handle.
- ``ours-ring``: the Table 3 transfer (12 ring candidates around the object), for scale.
- ``naive``: the anchor's grasp in a yaw-0 frame at the cloud's centroid.
- ``ndf`` / ``ndf-cad``: the NDF baseline (docs/ndf.md, transfer/ndf_runner.py) on the
  turned scan / on points sampled from the mesh at the turned pose (the paper's NDF ran
  on CAD-sampled points); the model of stage train_ndf, loaded once per worker. As the
  paper's protocol has it for every method, NDF starts from the candidates around the
  expert grasp at yaw 0 (the very draws ours gets, without their scale), not from random
  poses.

Every method's grasp at every yaw is lift-tested in PyBullet on the mug placed at that yaw
(stage `evaluate`'s trials); a rejected fit counts as a failure. Ours, ``ours-ring`` and every
method's opening use the settings stage `tune` chose on val for mugs-handle.

Normalised error: per grasp, pos/P + rot/R, where P [cm] and R [deg] are the largest
cell means over the table (or ``pos_norm_cm``/``rot_norm_deg``), then divided by the
largest cell mean of that sum, so the worst cell is 1 (the paper's "maximum 1").
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
import torch

from surfgrasp import io
from surfgrasp.artifacts import Workspace, load_scan, object_seed, read_grasp, read_index
from surfgrasp.config.schema import Config
from surfgrasp.eval.attempts import judge_part, trial_seed
from surfgrasp.eval.stats import success_summary
from surfgrasp.geometry.grasp import grasp_errors
from surfgrasp.geometry.transforms import invert_T, transform_points, yaw_of, yaw_T
from surfgrasp.ndf.model import NdfMissingError
from surfgrasp.objects.io import read_object
from surfgrasp.report.paper import TABLE2, TABLE2_YAWS
from surfgrasp.sim.parallel import TrialSpec, run_trials
from surfgrasp.training.config import PerturbConfig
from surfgrasp.training.fitting import perturb_candidates
from surfgrasp.transfer.baselines import transfer_naive
from surfgrasp.transfer.candidates import metres_to_units
from surfgrasp.transfer.choices import chosen_config, read_choices
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.ndf_runner import METHODS as NDF_METHODS
from surfgrasp.transfer.ndf_runner import NdfRunner
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.ours import fit_grasp, grasp_from_frame, transfer_ours
from surfgrasp.transfer.pool import Workers, map_jobs
from surfgrasp.transfer.result import GraspResult
from surfgrasp.transfer.surface_model import SurfaceModel, load_surface_model

log = logging.getLogger(__name__)


def turned(points: np.ndarray, T_W_O: np.ndarray, yaw_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 3), T_W_O) turned about the vertical axis through O's origin so that the
    object's yaw becomes ``yaw_rad``."""
    o = T_W_O[:3, 3]
    M = np.eye(4)
    M[:3, 3] = o
    M = M @ yaw_T(yaw_rad - yaw_of(T_W_O))
    M[:3, 3] -= M[:3, :3] @ o
    return transform_points(M, points), M @ T_W_O


@dataclass(frozen=True)
class Case:
    """One mug at one yaw perturbation."""

    name: str
    yaw_deg: float
    cloud_W: np.ndarray  # (N, 3) the turned scan [m]
    T_W_O: np.ndarray  # the turned true pose
    T_W_E: np.ndarray  # the expert grasp at this yaw
    T_W_E0: np.ndarray  # the expert grasp at yaw 0: where Table 2's candidates are drawn
    seed: int  # of this case's fitting


@dataclass(frozen=True)
class Context:
    """What a method may use besides the case: the surface model, the settings (``config``
    whole, e.g. for a baseline's own section) and the workspace (to load a model once)."""

    sm: SurfaceModel
    cfg: TransferConfig
    offset_m: float
    ws: Workspace
    config: Config
    cache: dict = field(default_factory=dict)  # what methods of one worker share (the NDF)


MethodFn = Callable[[Case], GraspResult]


def expert_candidates(
    sm: SurfaceModel, T_W_E0: np.ndarray, pc: PerturbConfig, generator: torch.Generator
) -> tuple[np.ndarray, torch.Tensor]:
    """(T_W_C (K, 4, 4) in model units, initial scale codes (K, 3)): se(3) perturbations of
    the frame whose unfitted grasp is the expert's, T_W_C0 = T_W_E0 inv(T_A_G)."""
    base = metres_to_units(T_W_E0 @ invert_T(sm.T_A_G), sm.metres_per_unit)
    T, scale0 = perturb_candidates(torch.tensor(base[None]), pc, generator)
    return T.double().numpy(), scale0


def case_candidates(ctx: Context, case: Case) -> tuple[np.ndarray, torch.Tensor]:
    """The case's candidates around its expert grasp at yaw 0 (:func:`expert_candidates`),
    drawn once per mug: the same at every yaw (only the mug turns) and for every method."""
    draw = torch.Generator().manual_seed(object_seed(ctx.cfg.seed, f"precision/{case.name}"))
    return expert_candidates(ctx.sm, case.T_W_E0, ctx.cfg.precision.candidates, draw)


def candidate_grasps(sm: SurfaceModel, T_W_C_units: np.ndarray) -> np.ndarray:
    """(K, 4, 4) the unfitted grasps of candidate frames in model units, in metres."""
    return np.stack([grasp_from_frame(sm, T) for T in T_W_C_units])


def _ours(ctx: Context) -> MethodFn:
    def run(case: Case) -> GraspResult:
        t0 = time.perf_counter()
        T, scale0 = case_candidates(ctx, case)
        gen = torch.Generator().manual_seed(case.seed)
        return fit_grasp(ctx.sm, case.cloud_W, T, ctx.cfg, gen, ctx.offset_m, scale0=scale0, t0=t0)[0]

    return run


def _ours_ring(ctx: Context) -> MethodFn:
    def run(case: Case) -> GraspResult:
        gen = torch.Generator().manual_seed(case.seed)
        return transfer_ours(ctx.sm, case.cloud_W, ctx.cfg, gen, ctx.offset_m)[0]

    return run


def _naive(ctx: Context) -> MethodFn:
    return lambda case: transfer_naive(ctx.sm, case.cloud_W, ctx.offset_m)


def _ndf_runner(ctx: Context) -> NdfRunner:
    """The worker's NDF (one per context, shared by ``ndf`` and ``ndf-cad``); a configured
    NDF method without stage train_ndf's model is an error, not a silent skip."""
    runner = ctx.cache.get("ndf")
    if runner is None:
        runner = NdfRunner.load(ctx.ws, ctx.config.ndf.transfer)
        if not runner.available:
            raise NdfMissingError(
                f"transfer.precision.methods: NDF needs a trained model in "
                f"{ctx.ws.ndf_model_dir} (stage train_ndf)"
            )
        ctx.cache["ndf"] = runner
    return runner


def _ndf(method: str) -> Callable[[Context], MethodFn]:
    def factory(ctx: Context) -> MethodFn:
        runner = _ndf_runner(ctx)

        def run(case: Case) -> GraspResult:
            # both NDF methods from the same case seed, as in stage transfer, and from ours' candidates
            starts = candidate_grasps(ctx.sm, case_candidates(ctx, case)[0])
            r = runner.transfer_one(
                ctx.ws, ctx.sm, case.name, case.cloud_W, case.T_W_O, case.seed, ctx.offset_m, method, starts
            )
            return with_cloud_opening(r, case.cloud_W, ctx.cfg.opening, ctx.cfg.max_opening_m)

        return run

    return factory


# Table 2's methods: name -> factory (called once per worker process, e.g. to load a model).
METHODS: dict[str, Callable[[Context], MethodFn]] = {
    "ours": _ours,
    "ours-ring": _ours_ring,
    "naive": _naive,
    **{m: _ndf(m) for m in NDF_METHODS},
}


def precision_config(config: Config, ws: Workspace) -> TransferConfig:
    """``transfer`` with the val choices of stage `tune` (artifacts/tune/choices.json) for the
    Table 3 row of Table 2's mugs and surface (mugs-handle): its sphere radius, pruning,
    acceptance threshold and opening rule. Without that row, ``transfer`` as configured."""
    tc, p = config.transfer, config.transfer.precision
    rows = [
        r
        for r, spec in tc.rows.items()
        if spec.surface == p.surface and set(p.families) <= set(spec.families)
    ]
    if not rows:
        return tc
    # the mugs' grasp location is the ring, so either row pattern gives the ring for ours-ring
    return chosen_config(tc, read_choices(ws.choices_file), rows[0], p.surface, "ring")


def load_methods(config: Config, root: Path) -> dict[str, MethodFn]:
    """The configured methods on the workspace at ``root`` (in each worker process), with the
    val choices (:func:`precision_config`)."""
    ws = Workspace(root)
    tc = precision_config(config, ws)
    sm = load_surface_model(ws, tc.precision.surface, quantile=tc.candidates.size_quantile)
    ctx = Context(sm, tc, config.sim.pregrasp_offset_m, ws, config)
    return {m: METHODS[m](ctx) for m in tc.precision.methods}


def run_case(fns: dict[str, MethodFn], case: Case) -> dict[str, GraspResult]:
    return {m: fn(case) for m, fn in fns.items()}


def precision_objects(ws: Workspace, families: list[str], surface: str) -> list[str]:
    return [
        e["name"]
        for e in read_index(ws)
        if e["split"] == "test"
        and e["family"] in families
        and surface in e["grasps"]
        and not e.get("group", "")  # Table 2 is on the family's own objects (no external group)
    ]


def object_cases(ws: Workspace, name: str, cfg: TransferConfig) -> list[Case]:
    """The object's scan turned to every configured yaw."""
    rec = load_scan(ws.scan_file(name))
    T_O_E = read_grasp(ws, name, cfg.precision.surface).T_obj_grasp
    pts = rec.scan.points.astype(np.float64)
    T_W_O0 = turned(pts, rec.scan.T_W_O, 0.0)[1]
    out = []
    for yaw in cfg.precision.yaws_deg:
        cloud, T_W_O = turned(pts, rec.scan.T_W_O, np.radians(yaw))
        out.append(
            Case(
                name,
                float(yaw),
                cloud,
                T_W_O,
                T_W_O @ T_O_E,
                T_W_O0 @ T_O_E,
                object_seed(cfg.seed, f"precision/{name}/{yaw:g}"),
            )
        )
    return out


def time_candidates(
    sm: SurfaceModel, ws: Workspace, names: list[str], cfg: TransferConfig, offset_m: float
) -> dict:
    """Mean wall time per object [s] of ours with each configured ring candidate count (yaw 0),
    on the first ``timing_objects`` objects. One untimed transfer runs first: a process's first
    fit pays one-off costs (thread pools, allocator, lazy set-up) that would otherwise be charged
    to the first count (8 candidates had timed slower than 12)."""
    p = cfg.precision
    names = names[: p.timing_objects] if p.timing_objects > 0 else names
    out: dict = {}
    if not names:
        return out
    warm = load_scan(ws.scan_file(names[0])).scan.points.astype(np.float64)
    transfer_ours(sm, warm, cfg, torch.Generator().manual_seed(0), offset_m)
    for n in p.timing_counts:
        c = replace(cfg, candidates=replace(cfg.candidates, count=n, yaw_step_deg=360.0 / n))
        times = []
        for name in names:
            rec = load_scan(ws.scan_file(name))
            t0 = time.perf_counter()
            cloud = rec.scan.points.astype(np.float64)
            transfer_ours(sm, cloud, c, torch.Generator().manual_seed(0), offset_m)
            times.append(time.perf_counter() - t0)
        out[str(n)] = float(np.mean(times))
    return out


def summarise(errs: dict, success: dict, methods: list[str], yaws: list[float], cfg: TransferConfig) -> dict:
    """Per method and yaw: medians and quartiles [cm, deg], the normalised error's mean and
    std, and the lift success (rate, 95% Wilson interval, n: one trial per mug).

    ``errs[method][yaw]``: (n, 2) position [m] and orientation [rad] errors per object;
    ``success[method][yaw]``: (n,) bool lift outcomes (the normalisation spans every method)."""
    arr = {(m, y): np.asarray(errs[m][y], float).reshape(-1, 2) for m in methods for y in yaws}
    cells = {k: np.column_stack([v[:, 0] * 100, np.degrees(v[:, 1])]) for k, v in arr.items()}
    P = cfg.precision.pos_norm_cm or max(v[:, 0].mean() for v in cells.values())
    R = cfg.precision.rot_norm_deg or max(v[:, 1].mean() for v in cells.values())
    raw = {k: v[:, 0] / max(P, 1e-9) + v[:, 1] / max(R, 1e-9) for k, v in cells.items()}
    top = max(float(v.mean()) for v in raw.values())
    out: dict = {m: {} for m in methods}
    for (m, y), v in cells.items():
        s = raw[(m, y)] / top
        lift = success_summary(list(success[m][y]), [0.0] * len(success[m][y]))
        out[m][f"{y:g}"] = {
            "pos_err_median_cm": float(np.median(v[:, 0])),
            "rot_err_median_deg": float(np.median(v[:, 1])),
            # the spread the report's figure draws: the quartiles over the mugs
            "pos_err_quartiles_cm": [float(q) for q in np.percentile(v[:, 0], (25, 75))],
            "rot_err_quartiles_deg": [float(q) for q in np.percentile(v[:, 1], (25, 75))],
            "normalized_err_mean": float(s.mean()),
            "normalized_err_std": float(s.std()),
            **{k: lift[k] for k in ("success_rate", "ci_low", "ci_high", "n")},
        }
    out["methods"] = list(methods)
    out["normalisation"] = {"pos_cm": float(P), "rot_deg": float(R), "sum_max": top}
    return out


def markdown_table(summary: dict, yaws: list[float]) -> str:
    """Table 2 (normalised error, median cm / deg, lift success) beside the paper's numbers."""
    head = "| method | " + " | ".join(f"{y:g} deg" for y in yaws) + " |"
    lines = [head, "|" + " --- |" * (len(yaws) + 1)]
    for m in summary["methods"]:
        cells = [summary[m][f"{y:g}"] for y in yaws]
        lines.append(
            f"| {m} (normalised) | "
            + " | ".join(f"{c['normalized_err_mean']:.2f} ± {c['normalized_err_std']:.2f}" for c in cells)
            + " |"
        )
        lines.append(
            f"| {m} (median cm / deg) | "
            + " | ".join(f"{c['pos_err_median_cm']:.2f} / {c['rot_err_median_deg']:.1f}" for c in cells)
            + " |"
        )
        lines.append(
            f"| {m} (lift success %) | "
            + " | ".join(
                f"{100 * c['success_rate']:.0f} [{100 * c['ci_low']:.0f}, {100 * c['ci_high']:.0f}]"
                f" (n={c['n']})"
                for c in cells
            )
            + " |"
        )
    for m, per_yaw in TABLE2.items():
        paper = [per_yaw[TABLE2_YAWS.index(int(y))] if int(y) in TABLE2_YAWS else None for y in yaws]
        lines.append(
            f"| paper {m} (normalised / success %) | "
            + " | ".join("-" if v is None else f"{v[0]:.2f} ± {v[1]:.1f} / {v[2]}" for v in paper)
            + " |"
        )
    return "\n".join(lines) + "\n"


def lift_outcomes(
    ws: Workspace,
    cfg: Config,
    cases: list[Case],
    grasps: dict[str, list[GraspResult]],
    workers: Workers | None = None,
) -> dict[str, list[bool]]:
    """{method: [success per case]}: every grasp lift-tested, as stage `evaluate` does, on its
    mug placed upright at the case's yaw (the grasp in the mug's frame); no grasp (a rejected
    fit) is a failure without simulating. ``workers``: the caller's pool."""
    objects = {n: read_object(ws.object_dir(n)) for n in dict.fromkeys(c.name for c in cases)}
    keys, specs = [], []
    for m, results in grasps.items():
        for c, r in zip(cases, results):
            keys.append(m)
            specs.append(
                TrialSpec(
                    objects[c.name],
                    r.opening_m,
                    T_O_G=invert_T(c.T_W_O) @ r.T_world_grasp,
                    yaw_rad=yaw_of(c.T_W_O),
                    seed=trial_seed(cfg.sim, c.name, 0),
                    sim_cfg=cfg.sim,
                )
                if r.accepted
                else None
            )
    todo = [s for s in specs if s is not None]
    log.info(
        "precision: %d lift trials (%d without a grasp) on %d processes",
        len(todo),
        len(specs) - len(todo),
        cfg.evaluate.processes,
    )
    done = iter(run_trials(todo, processes=cfg.evaluate.processes, workers=workers))
    out: dict[str, list[bool]] = {m: [] for m in grasps}
    surface = cfg.transfer.precision.surface
    for m, s in zip(keys, specs):  # on the handle, as every Table 3 trial is judged on its part
        out[m].append(bool(judge_part(next(done), surface, s, cfg.sim).success) if s is not None else False)
    return out


def run_precision(cfg: Config, ws: Workspace, trace) -> dict:
    tc, p = precision_config(cfg, ws), cfg.transfer.precision
    unknown = [m for m in p.methods if m not in METHODS]
    if unknown:
        raise ValueError(f"transfer.precision.methods: unknown {unknown} (known: {sorted(METHODS)})")
    sm = load_surface_model(ws, p.surface, quantile=tc.candidates.size_quantile)
    names = precision_objects(ws, p.families, p.surface)
    if not names:
        raise ValueError(f"precision: no test objects of {p.families} with a '{p.surface}' expert grasp")
    cases = [c for n in names for c in object_cases(ws, n, tc)]
    # Cases are independent and seeded one by one: single-threaded workers give the same
    # grasps in the same order as one process (surfgrasp/transfer/pool.py).
    log.info(
        "precision: %d mugs x %d yaws, methods %s, on %d processes",
        len(names),
        len(p.yaws_deg),
        p.methods,
        cfg.evaluate.processes,
    )
    with Workers(cfg.evaluate.processes) as workers:  # one pool for the transfers and the lifts
        outputs = map_jobs(
            run_case, cases, partial(load_methods, cfg), ws.root, cfg.evaluate.processes, workers=workers
        )
        grasps = {m: [o[m] for o in outputs] for m in p.methods}
        lifted = lift_outcomes(ws, cfg, cases, grasps, workers)
    errs = {m: {y: [] for y in p.yaws_deg} for m in p.methods}
    success = {m: {y: [] for y in p.yaws_deg} for m in p.methods}
    for m in p.methods:
        for c, r, ok in zip(cases, grasps[m], lifted[m]):
            errs[m][c.yaw_deg].append(grasp_errors(r.T_world_grasp, c.T_W_E))
            success[m][c.yaw_deg].append(ok)
    summary = summarise(errs, success, p.methods, p.yaws_deg, tc)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the workers: the time of one object on one core
    try:
        summary["time_s"] = time_candidates(sm, ws, names, tc, cfg.sim.pregrasp_offset_m)
    finally:
        torch.set_num_threads(threads)
    summary["method_time_s"] = {m: float(np.mean([r.time_s for r in grasps[m]])) for m in p.methods}
    nc = cfg.ndf.transfer
    summary["ndf_time_s"] = {
        m: {
            "per_transfer_mean": float(np.mean([r.time_s for r in grasps[m]])),
            "per_transfer_max": float(np.max([r.time_s for r in grasps[m]])),
            "transfers": len(grasps[m]),
            "starts": len(grasps[m][0].extra["start_losses"]) if grasps[m] else 0,
            "steps": nc.steps,
        }
        for m in p.methods
        if m in NDF_METHODS
    }
    summary["objects"] = len(names)
    table = markdown_table(summary, p.yaws_deg)
    io.write_text(ws.precision_table, table)
    log.info("precision (Table 2):\n%s", table)
    for y in p.yaws_deg:
        trace.step(int(y))
        for m in p.methods:
            trace.scalar(f"metrics/{m}/normalized_err", summary[m][f"{y:g}"]["normalized_err_mean"])
            trace.scalar(f"metrics/{m}/success_rate", summary[m][f"{y:g}"]["success_rate"])
    return summary
