"""Stage `auto`: calibrate ``--surface auto`` on val and measure how often it picks a
surface that lifts, on val and on test objects (transfer/auto.py has the rules).

Every surface model is fitted to every chosen object's scan at its first yaw, as
``--surface auto`` fits an object of unknown type: the ring of candidates, each surface's
fitting settings, threshold and opening rule as stage `tune` chose them (per surface, never
per row), one fit seed per object for all surfaces. Each surface's best grasp is checked on
the cloud (transfer/feasibility.py) and lift-tested in PyBullet whatever its fit error.

1. **Calibration (val).** Per surface, a logistic model of the lift outcome on the log fit
   error and the feasibility verdict, over every val object of every family (so the handle
   model is also calibrated on the boxes it fits well and does not lift).
2. **Rule (val).** Each rule picks one surface per object; a pick succeeds when its grasp is
   accepted and lifts. ``auto.rule`` stays unless another rule has more val successes.
3. **Report (val and test).** Every rule's success rate with its Wilson interval, beside the
   oracle (some surface's grasp lifts) and, per family on test, the picks of the rule in force.
   Each group of ``auto.groups`` (objects of ``data.prepare.external`` with that ``group``,
   such as the real development set) is scored the same way, apart: its test objects at
   their first yaw. Its val objects join val (calibration and rule), as they join stage
   tune's evidence; its test objects never enter the test set's figure.

Outputs: artifacts/auto/calibration.json (read by the CLI), artifacts/auto/fits.json (every
fit and lift), metrics/auto.json.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import torch

from surfgrasp.artifacts import Workspace, load_scan, read_index
from surfgrasp.config.compose import ConfigError
from surfgrasp.config.schema import Config
from surfgrasp.eval.attempts import Attempt, run_attempts
from surfgrasp.eval.stats import most_successes, success_summary
from surfgrasp.transfer.auto import Calibration, Logistic, SurfaceFit, checked_fit, fit_logistic, pick
from surfgrasp.transfer.choices import Choices, read_choices, surface_config
from surfgrasp.transfer.config import AutoRule, FeasibilityConfig, TransferConfig
from surfgrasp.transfer.feasibility import Feasibility
from surfgrasp.transfer.ours import OursRequest, transfer_ours_many
from surfgrasp.transfer.pool import Workers, map_batches
from surfgrasp.transfer.result import GraspResult
from surfgrasp.transfer.rows import fit_seed, load_models, load_models_at

log = logging.getLogger(__name__)

SPLITS = ("val", "test")


@dataclass(frozen=True)
class AutoJob:
    """One surface model fitted to one object's first-yaw scan (picklable)."""

    name: str
    surface: str
    scan_file: str
    cfg: TransferConfig
    seed: int
    offset_m: float
    feasibility: FeasibilityConfig


@dataclass
class ObjectFits:
    """One object: its family and split, and per surface the fit, the lift and its motion."""

    name: str
    family: str
    split: str
    fits: list[SurfaceFit]
    lifted: list[bool]
    motion_cm: list[float]

    def success(self, i: int) -> bool:
        """The i-th surface's grasp is a grasp (accepted) and lifts."""
        return bool(self.fits[i].result.accepted and self.lifted[i])


def auto_fits(models: dict, jobs: list[AutoJob]) -> list[tuple[GraspResult, Feasibility, np.ndarray, float]]:
    """(grasp, its checks, the scan's T_W_O, its yaw) of each job (no calibration yet); the
    fits of one surface in batches of ``batch_objects`` (transfer_ours_many)."""
    recs = [load_scan(Path(j.scan_file)) for j in jobs]
    clouds = [r.scan.points.astype(np.float64) for r in recs]
    requests = [
        OursRequest(models[j.surface], c, j.cfg, torch.Generator().manual_seed(j.seed), j.offset_m)
        for j, c in zip(jobs, clouds)
    ]
    done = transfer_ours_many(requests, batch=jobs[0].cfg.batch_objects) if jobs else []
    out = []
    for j, c, rec, (res, _) in zip(jobs, clouds, recs, done):
        f = checked_fit(j.surface, c, res, j.offset_m, j.feasibility, None)
        out.append((f.result, f.feasibility, rec.scan.T_W_O, rec.yaw))
    return out


def chosen_objects(index: list[dict], families: list[str], split: str, per_family: int) -> list[dict]:
    """The first ``per_family`` objects (0: all) of each family in ``split``, in index order;
    objects of a group (data.prepare.external's ``group``) are not among them."""
    out, count = [], Counter()
    for e in index:
        if e["split"] == split and e["family"] in families and not e.get("group", ""):
            if per_family and count[e["family"]] >= per_family:
                continue
            count[e["family"]] += 1
            out.append(e)
    return out


def group_objects(index: list[dict], group: str) -> list[dict]:
    """Every object of ``group``, whatever its split and family, in index order."""
    return [e for e in index if e.get("group", "") == group]


def auto_entries(
    index: list[dict], families: list[str], val_objects: int, test_objects: int, groups: list[str]
) -> dict[str, list[dict]]:
    """split or group -> the objects it scores. Val and test as :func:`chosen_objects` picks
    them; a group's val objects join val (they take part in the calibration and the rule, as
    stage tune's evidence takes them), and its test objects are scored apart under the
    group's name (``ObjectFits.split``)."""
    entries = {
        "val": chosen_objects(index, families, "val", val_objects),
        "test": chosen_objects(index, families, "test", test_objects),
    }
    for group in groups:
        grouped = group_objects(index, group)
        entries["val"] += [e for e in grouped if e["split"] == "val"]
        entries[group] = [e for e in grouped if e["split"] == "test"]
        if not entries[group]:
            log.warning("auto: group %r has no test objects in data/meshes/index.json; not scored", group)
    return entries


def calibrate(objects: list[ObjectFits], surfaces: list[str], ridge: float) -> dict[str, Logistic]:
    """surface -> Logistic on the val objects' lift outcomes."""
    out = {}
    for k, s in enumerate(surfaces):
        errs = [o.fits[k].result.fit_error for o in objects]
        feasible = [o.fits[k].feasibility.feasible for o in objects]
        lifted = [o.lifted[k] for o in objects]
        if any(np.isfinite(errs)):
            out[s] = fit_logistic(errs, feasible, lifted, ridge)
    return out


def with_calibration(objects: list[ObjectFits], models: dict[str, Logistic]) -> None:
    """Set every fit's p_success under its surface's model (None for a surface without one)."""
    for o in objects:
        for f in o.fits:
            m = models.get(f.surface)
            f.p_success = m.p(f.result.fit_error, f.feasibility.feasible) if m is not None else None


def rule_summary(objects: list[ObjectFits], rule: AutoRule) -> dict:
    picks = [pick(o.fits, rule) for o in objects]
    return success_summary(
        [o.success(i) for o, i in zip(objects, picks)],
        [o.motion_cm[i] if o.success(i) else 0.0 for o, i in zip(objects, picks)],
    )


def oracle_summary(objects: list[ObjectFits]) -> dict:
    ok = [any(o.success(i) for i in range(len(o.fits))) for o in objects]
    return success_summary(ok, [0.0] * len(ok))


def feasibility_summary(objects: list[ObjectFits]) -> dict:
    """How the feasibility check splits the grasps that lift and those that do not."""
    pairs = [(o.success(i), f.feasibility.feasible) for o in objects for i, f in enumerate(o.fits)]
    working = [feas for ok, feas in pairs if ok]
    failing = [feas for ok, feas in pairs if not ok]
    return {
        "working": len(working),
        "working_not_feasible": int(sum(not x for x in working)),
        "failing": len(failing),
        "failing_not_feasible": int(sum(not x for x in failing)),
    }


def family_picks(objects: list[ObjectFits], rule: AutoRule) -> dict:
    out: dict[str, dict] = {}
    for fam in dict.fromkeys(o.family for o in objects):
        objs = [o for o in objects if o.family == fam]
        picks = [pick(o.fits, rule) for o in objs]
        out[fam] = {
            **rule_summary(objs, rule),
            "picked": dict(Counter(o.fits[i].surface for o, i in zip(objs, picks))),
            "oracle": oracle_summary(objs)["success_rate"],
        }
    return out


def run_fits(cfg: Config, ws: Workspace, choices: Choices) -> tuple[list[ObjectFits], list[str]]:
    """Every surface on every chosen val and test object: fits, checks and lifts."""
    tc, au = cfg.transfer, cfg.auto
    for group in au.groups:
        if group in (*SPLITS, "train", ""):
            raise ConfigError(
                f"auto.groups: {group!r} is not a group name; a group is one of data.prepare.external's "
                "`group` values (for example 'real'), not a split"
            )
    surfaces = sorted({r.surface for r in tc.rows.values()})
    models = load_models(ws, set(surfaces), tc.candidates.size_quantile)
    surfaces = [s for s in surfaces if s in models]
    if not surfaces:
        raise FileNotFoundError(f"{ws.models_dir}: no trained surface model (run `dvc repro train`)")
    families = list(dict.fromkeys(f for r in tc.rows.values() for f in r.families))
    entries = auto_entries(read_index(ws), families, au.val_objects, au.test_objects, au.groups)
    configs = {s: surface_config(tc, choices, s) for s in surfaces}
    jobs, owners = [], []
    for split, split_entries in entries.items():
        for e in split_entries:
            seed = fit_seed(tc.seed, "auto", e["name"], 0)
            for s in surfaces:
                jobs.append(
                    AutoJob(
                        e["name"],
                        s,
                        str(ws.scan_file(e["name"], 0)),
                        configs[s],
                        seed,
                        cfg.sim.pregrasp_offset_m,
                        tc.feasibility,
                    )
                )
                owners.append((split, e))
    log.info(
        "auto: %d fits (%d surfaces x %s objects) on %d processes",
        len(jobs),
        len(surfaces),
        " + ".join(f"{len(v)} {k}" for k, v in entries.items()),
        au.processes,
    )
    loader = partial(load_models_at, surfaces=tuple(surfaces), quantile=tc.candidates.size_quantile)
    with Workers(au.processes) as workers:  # one pool for the fits and the lifts
        done = map_batches(
            auto_fits,
            jobs,
            loader,
            ws.root,
            au.processes,
            tc.batch_objects,
            key=lambda j: j.surface,
            workers=workers,
        )
        attempts = [
            Attempt(
                f"auto/{split}", job.name, f"auto/{job.surface}", res.T_world_grasp, res.opening_m, T_W_O, yaw
            )
            for (split, _), job, (res, _, T_W_O, yaw) in zip(owners, jobs, done)
        ]
        lifts = run_attempts(attempts, ws, cfg.sim, au.processes, workers=workers)
    objects: list[ObjectFits] = []
    n = len(surfaces)
    for i in range(0, len(jobs), n):
        split, e = owners[i]
        fits = [SurfaceFit(jobs[i + k].surface, done[i + k][0], done[i + k][1], None) for k in range(n)]
        lifted = [bool(lifts[i + k] and lifts[i + k].success) for k in range(n)]
        motion = [float(lifts[i + k].post_grasp_motion_cm) if lifted[k] else 0.0 for k in range(n)]
        objects.append(ObjectFits(e["name"], e["family"], split, fits, lifted, motion))
    return objects, surfaces


def run_auto(cfg: Config, ws: Workspace, trace=None) -> tuple[Calibration, dict, list[dict]]:
    """The calibration, metrics/auto.json and the rows of fits.json (module docstring)."""
    au = cfg.auto
    choices = read_choices(ws.choices_file)
    objects, surfaces = run_fits(cfg, ws, choices)
    val = [o for o in objects if o.split == "val"]
    if not val:
        raise ValueError("stage auto: no val object of a Table 3 family to calibrate on")
    models = calibrate(val, surfaces, au.ridge)
    with_calibration(objects, models)
    by_split = {split: [o for o in objects if o.split == split] for split in (*SPLITS, *au.groups)}
    evidence = {r.value: rule_summary(val, r) for r in AutoRule}
    chosen = AutoRule(most_successes(evidence, au.rule.value, au.min_gain))
    calibration = Calibration(models, chosen)
    metrics: dict = {
        "rule": chosen.value,
        "configured_rule": au.rule.value,
        "min_gain": au.min_gain,
        "surfaces": surfaces,
        "calibration": {s: m.to_json() for s, m in calibration.surfaces.items()},
        # the val evidence of each calibration: [fit error, lifted, feasible] per val object (the plot)
        "val_points": {
            s: [
                [
                    round(float(o.fits[k].result.fit_error), 6),
                    int(o.lifted[k]),
                    int(o.fits[k].feasibility.feasible),
                ]
                for o in val
                if np.isfinite(o.fits[k].result.fit_error)
            ]
            for k, s in enumerate(surfaces)
        },
    }
    for split, objs in by_split.items():
        if not objs:
            continue
        scores = {
            "objects": len(objs),
            "rules": {r.value: rule_summary(objs, r) for r in AutoRule},
            "oracle": oracle_summary(objs),
            "feasibility": feasibility_summary(objs),
            "families": family_picks(objs, chosen),
        }
        if split in SPLITS:
            metrics[split] = scores
        else:  # a group: under "groups", so that no group name can stand for a split
            metrics.setdefault("groups", {})[split] = scores
    log.info(
        "auto: rule %s; val %s, test %s of objects lifted by the pick",
        chosen.value,
        f"{metrics['val']['rules'][chosen.value]['success_rate']:.2f}",
        f"{metrics['test']['rules'][chosen.value]['success_rate']:.2f}" if "test" in metrics else "-",
    )
    rows = [
        {
            "object": o.name,
            "family": o.family,
            "split": o.split,
            "picked": {r.value: o.fits[pick(o.fits, r)].surface for r in AutoRule},
            "surfaces": {f.surface: {**f.to_json(), "lifted": o.lifted[k]} for k, f in enumerate(o.fits)},
        }
        for o in objects
    ]
    if trace is not None:
        trace_objects(trace, ws, by_split, chosen, au.trace_objects)
    return calibration, metrics, rows


def trace_objects(trace, ws: Workspace, by_split: dict, rule: AutoRule, per_split: int) -> None:
    """The first objects of each split: the cloud and every surface's grasp, the pick named."""
    from surfgrasp.tracking.trace import TRACE_SPACING_M

    for row, split in enumerate(by_split):
        for col, o in enumerate(by_split[split][:per_split]):
            base = f"world/{split}/{o.name}"
            shift = np.eye(4)
            shift[:2, 3] = (col * TRACE_SPACING_M, row * TRACE_SPACING_M)
            trace.pose(base, shift, static=True)
            cloud = load_scan(ws.scan_file(o.name, 0)).scan.points
            trace.points(f"{base}/cloud", cloud, radius=0.001, static=True)
            picked = pick(o.fits, rule)
            for k, f in enumerate(o.fits):
                p = "-" if f.p_success is None else f"{f.p_success:.2f}"
                label = (
                    f"{f.surface}{' (picked)' if k == picked else ''}: err {f.result.fit_error:.3f}, p {p}, "
                    f"{'feasible' if f.feasibility.feasible else 'not feasible'}, "
                    f"{'lifts' if o.lifted[k] else 'drops'}"
                )
                trace.frame(f"{base}/grasps/{f.surface}", f.result.T_world_grasp, static=True, label=label)
