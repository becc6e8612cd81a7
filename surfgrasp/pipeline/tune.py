"""Stage `tune`: choose the transfer settings on the val split (never on test objects).

Our transfer runs on every val object of every Table 3 row at ``tune.yaws`` of its scanned
yaws, and every best grasp is lift-tested in PyBullet (whatever its fit error, so that the
acceptance threshold can be chosen from the same trials). The choices are made one after
the other, each keeping the ones before it (a small coordinate-wise search, sized for a CPU):

1. per row, the candidate pattern: the ring, or the object type's declared grasp location
   (``grasp_location`` in data/meshes/index.json; only where that is not the ring);
2. per surface, ``scale_prior`` from ``tune.scale_prior`` (the scale codes centred on the
   anchor's size or on the cloud's measured size), pooled over the surface's rows;
3. per surface, ``sphere_radius`` from ``tune.sphere_radius``;

   in steps 2 and 3 a row keeps its own value where val shows it needs one: where its own
   trials succeed at least ``tune.row_margin`` more times with another value than with the
   surface's pooled choice (then it takes its best; the later steps fit it at that value);
4. per surface, ``prune_keep`` from ``tune.prune_keep`` together with the candidate read-out
   ``transfer.select``: the best fit's grasp, or the lowest-error kept candidate whose grasp
   passes the cloud checks (transfer/feasibility.py). Together, because the feasible read-out
   looks among the kept candidates; both read-outs come off the same fits, so the read-out
   costs only the lift trials of the grasps that differ;
5. per surface, the opening rule: the method's own opening or the one read off the cloud;
6. per surface, ``max_fit_error`` from ``tune.max_fit_error`` (a threshold on the same fits:
   the surface models' fit errors are not comparable, so each gets its own);
7. per surface, NOCS's own opening rule, on NOCS's val trials: each row's val objects at
   their first ``transfer.nocs.scan_yaws`` yaws, every configured yaw error, the family's
   representative (as stage `transfer` runs NOCS), each grasp lifted with both openings.
   A baseline gets its best setting on val, as ours does.

The score is the number of successful val trials. A step keeps the value in force before it
(``transfer``'s configured value, the ring, the configured opening rule and read-out) unless another value
has at least ``tune.min_gain`` more successful val trials, so a setting changes only when val
shows it helps, and not on one trial (a val pass of 6 objects per row at one yaw moves by one
trial on float noise: another machine's retrained model). Outputs: artifacts/tune/choices.json (read by stage
`transfer`), artifacts/tune/trials.json and metrics/tune.json (row -> setting -> success_rate,
ci_low, ci_high, post_grasp_motion_cm, n; plus the choices).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
import torch

from surfgrasp.artifacts import Workspace, load_scan, read_index
from surfgrasp.config.schema import Config
from surfgrasp.eval.attempts import Attempt, run_attempts
from surfgrasp.eval.stats import most_successes as pick
from surfgrasp.eval.stats import success_summary
from surfgrasp.geometry.transforms import yaw_of
from surfgrasp.training.config import ScalePrior
from surfgrasp.transfer.baselines import nocs_representatives, transfer_nocs
from surfgrasp.transfer.choices import Choices, object_config, resolve_pattern
from surfgrasp.transfer.config import Select, TransferConfig
from surfgrasp.transfer.opening import with_cloud_opening
from surfgrasp.transfer.ours import OursRequest, select_grasp, transfer_ours_many
from surfgrasp.transfer.pool import Workers, map_batches
from surfgrasp.transfer.rows import fit_seed, load_models, load_models_at, row_objects

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Setting:
    """One candidate setting of a row: pattern choice and the surface's fitting values."""

    pattern: str  # "ring" or "location"
    scale_prior: str  # "anchor" or "measured" (transfer.fit.scale_prior)
    sphere_radius: float
    prune_keep: int

    def label(self) -> str:
        return f"{self.pattern}/{self.scale_prior}/r{self.sphere_radius:g}/keep{self.prune_keep}"

    def fit(self) -> dict:
        """The setting's ``transfer.fit`` overrides (choices.py ``FIT_KEYS``)."""
        return {
            "scale_prior": self.scale_prior,
            "sphere_radius": self.sphere_radius,
            "prune_keep": self.prune_keep,
        }


@dataclass
class Outcome:
    """One val trial of one setting: the fit and both openings' lift results, for the best
    candidate's grasp and (``feasible``) for the ``transfer.select: feasible`` read-out."""

    obj: str
    yaw_index: int
    fit_error: float
    success: dict  # opening rule ("own", "cloud") -> bool
    motion_cm: dict  # opening rule -> cm (0 on failure)
    # opening rule -> (fit error, success, motion cm) of the lowest-error feasible candidate's
    # grasp where it is not the best candidate's (a rule absent: the same grasp)
    feasible: dict = field(default_factory=dict)

    def under(self, rule: str, select: str) -> tuple[float, bool, float]:
        """(fit error, success, motion cm) of the grasp that ``select`` reads out."""
        if select == Select.feasible.value and rule in self.feasible:
            return self.feasible[rule]
        return self.fit_error, self.success[rule], self.motion_cm[rule]


@dataclass
class NocsOutcome:
    """One val trial of NOCS at one yaw error, lifted with both openings."""

    obj: str
    yaw_index: int
    yaw_error_deg: float
    success: dict  # opening rule ("own", "cloud") -> bool
    motion_cm: dict  # opening rule -> cm (0 on failure)


@dataclass(frozen=True)
class TuneJob:
    """One fit of one setting on one val scan (picklable, for transfer/pool.py)."""

    row: str
    setting: Setting
    name: str
    yaw_index: int
    surface: str
    scan_file: str
    cfg: TransferConfig
    seed: int
    offset_m: float


def tune_fits(models: dict, jobs: list[TuneJob]) -> list[tuple[dict, np.ndarray, float]]:
    """Ours on each val scan: ({(select, opening rule): its grasp}, the scan's T_W_O, its yaw)
    for both read-outs of ``transfer.select`` and both openings (our own, the cloud's); fits
    of one surface and setting in batches of ``batch_objects`` (transfer_ours_many)."""
    recs = [load_scan(Path(j.scan_file)) for j in jobs]
    clouds = [r.scan.points.astype(np.float64) for r in recs]
    requests = [
        OursRequest(
            models[j.surface],
            c,
            replace(j.cfg, opening=replace(j.cfg.opening, surfaces=[]), select=Select.best),
            torch.Generator().manual_seed(j.seed),
            j.offset_m,
        )
        for j, c in zip(jobs, clouds)
    ]
    done = transfer_ours_many(requests, batch=jobs[0].cfg.batch_objects) if jobs else []
    out = []
    for j, r, c, rec, (own, fit) in zip(jobs, requests, clouds, recs, done):
        oc = j.cfg
        cloud_open = with_cloud_opening(own, c, replace(oc.opening, surfaces=[j.surface]), oc.max_opening_m)
        grasps = {(Select.best.value, "own"): own, (Select.best.value, "cloud"): cloud_open}
        for rule, opening in (("own", []), ("cloud", [j.surface])):
            fc = replace(oc, opening=replace(oc.opening, surfaces=opening), select=Select.feasible)
            grasps[(Select.feasible.value, rule)] = select_grasp(r.sm, c, fc, fit, j.offset_m)
        out.append((grasps, rec.scan.T_W_O, rec.yaw))
    return out


class ValRunner:
    """Runs (and caches) our transfer plus lift trials of a setting on a row's val objects."""

    def __init__(self, cfg: Config, ws: Workspace, workers: Workers | None = None):
        self.cfg, self.ws = cfg, ws
        self.workers = workers  # one pool for every round's fits and lifts
        self.index = read_index(ws)
        tc = cfg.transfer
        self.models = load_models(ws, {r.surface for r in tc.rows.values()}, tc.candidates.size_quantile)
        self.cache: dict[tuple[str, Setting], list[Outcome]] = {}
        yaws = cfg.tune.yaws or cfg.sim.scan_yaws
        if yaws > cfg.sim.scan_yaws:
            raise ValueError(f"tune.yaws = {yaws}: only sim.scan_yaws = {cfg.sim.scan_yaws} yaws are scanned")
        self.yaws = yaws

    def rows(self) -> list[str]:
        """The Table 3 rows with a surface model and at least one val object."""
        return [
            r for r, s in self.cfg.transfer.rows.items() if s.surface in self.models and self.objects(r) > 0
        ]

    def objects(self, row: str) -> int:
        return len(row_objects(self.index, self.cfg.transfer.rows[row], "val"))

    def locations(self, row: str) -> set[str]:
        return {e["grasp_location"] for e in row_objects(self.index, self.cfg.transfer.rows[row], "val")}

    def run(self, jobs: list[tuple[str, Setting]]) -> None:
        """Fit every (row, setting) not cached yet on the val objects, then lift all at once."""
        todo = [j for j in dict.fromkeys(jobs) if j not in self.cache]
        if not todo:
            return
        tc = self.cfg.transfer
        fits = []
        for row, st in todo:
            spec = tc.rows[row]
            for e in row_objects(self.index, spec, "val"):
                oc = object_config(tc, resolve_pattern(st.pattern, e["grasp_location"]), st.fit(), None)
                for k in range(self.yaws):
                    fits.append(
                        TuneJob(
                            row,
                            st,
                            e["name"],
                            k,
                            spec.surface,
                            str(self.ws.scan_file(e["name"], k)),
                            oc,
                            fit_seed(tc.seed, row, e["name"], k),
                            self.cfg.sim.pregrasp_offset_m,
                        )
                    )
        log.info(
            "tune: %d fits of %d settings on %d processes", len(fits), len(todo), self.cfg.tune.processes
        )
        loader = partial(
            load_models_at, surfaces=tuple(sorted(self.models)), quantile=tc.candidates.size_quantile
        )
        done = map_batches(
            tune_fits,
            fits,
            loader,
            self.ws.root,
            self.cfg.tune.processes,
            tc.batch_objects,
            key=lambda j: (j.surface, repr(j.cfg.fit)),
            workers=self.workers,
        )
        # the same grasp under both read-outs is lifted once (run_attempts simulates a repeated
        # grasp once)
        attempts = [
            Attempt(
                job.row,
                job.name,
                f"tune/{sel}/{rule}",
                g.T_world_grasp,
                g.opening_m,
                T_W_O,
                yaw,
                job.yaw_index,
                job.surface,
            )
            for job, (grasps, T_W_O, yaw) in zip(fits, done)
            for (sel, rule), g in grasps.items()
        ]
        results = iter(
            run_attempts(attempts, self.ws, self.cfg.sim, self.cfg.tune.processes, workers=self.workers)
        )
        for job, (grasps, _, _) in zip(fits, done):
            lifted = {key: next(results) for key in grasps}
            ok = {key: bool(x and x.success) for key, x in lifted.items()}
            motion = {key: x.post_grasp_motion_cm if ok[key] and x else 0.0 for key, x in lifted.items()}
            best, feas = Select.best.value, Select.feasible.value
            self.cache.setdefault((job.row, job.setting), []).append(
                Outcome(
                    job.name,
                    job.yaw_index,
                    grasps[(best, "own")].fit_error,
                    {rule: ok[(best, rule)] for rule in ("own", "cloud")},
                    {rule: motion[(best, rule)] for rule in ("own", "cloud")},
                    {
                        rule: (grasps[(feas, rule)].fit_error, ok[(feas, rule)], motion[(feas, rule)])
                        for rule in ("own", "cloud")
                        if grasps[(feas, rule)].extra["candidate"] != grasps[(best, rule)].extra["candidate"]
                    },
                )
            )

    def outcomes(self, row: str, st: Setting) -> list[Outcome]:
        return self.cache[(row, st)]

    def nocs_outcomes(self, rows: list[str]) -> dict[str, list[NocsOutcome]]:
        """NOCS's val trials of ``rows`` (module docstring, step 7), lifted all at once."""
        tc = self.cfg.transfer
        reps = nocs_representatives(self.ws, self.index, tc)
        yaws = min(tc.nocs.scan_yaws or self.yaws, self.yaws)
        keys, attempts = [], []
        for row in rows:
            spec = tc.rows[row]
            for e in row_objects(self.index, spec, "val"):
                for k in range(yaws):
                    rec = load_scan(self.ws.scan_file(e["name"], k))
                    cloud = rec.scan.points.astype(np.float64)
                    rep, yaw = reps[(e["family"], spec.surface)], yaw_of(rec.scan.T_W_O)
                    for err in tc.nocs.yaw_errors_deg:
                        own = transfer_nocs(rep, cloud, yaw, err, self.cfg.sim.pregrasp_offset_m)
                        opening = replace(tc.opening, nocs_surfaces=[spec.surface])
                        wide = with_cloud_opening(own, cloud, opening, tc.max_opening_m)
                        keys.append((row, e["name"], k, float(err)))
                        attempts += [
                            Attempt(
                                row,
                                e["name"],
                                f"tune/nocs/{rule}",
                                r.T_world_grasp,
                                r.opening_m,
                                rec.scan.T_W_O,
                                rec.yaw,
                                k,
                                spec.surface,
                            )
                            for rule, r in (("own", own), ("cloud", wide))
                        ]
        log.info(
            "tune: %d NOCS val trials (both openings) on %d processes", len(attempts), self.cfg.tune.processes
        )
        results = run_attempts(attempts, self.ws, self.cfg.sim, self.cfg.tune.processes, workers=self.workers)
        out: dict[str, list[NocsOutcome]] = {r: [] for r in rows}
        for i, (row, name, k, err) in enumerate(keys):
            res = {"own": results[2 * i], "cloud": results[2 * i + 1]}
            ok = {rule: bool(x and x.success) for rule, x in res.items()}
            motion = {rule: x.post_grasp_motion_cm if ok[rule] and x else 0.0 for rule, x in res.items()}
            out[row].append(NocsOutcome(name, k, err, ok, motion))
        return out


def successes(outcomes: list[Outcome], rule: str, max_fit_error: float, select: str = "best") -> list[bool]:
    """Per trial: the grasp ``select`` reads out, held by ``rule``'s opening and accepted
    under the threshold."""
    return [ok and err <= max_fit_error for err, ok, _ in (o.under(rule, select) for o in outcomes)]


def summary(outcomes: list[Outcome], rule: str, max_fit_error: float, select: str = "best") -> dict:
    ok = successes(outcomes, rule, max_fit_error, select)
    return success_summary(ok, [o.under(rule, select)[2] for o in outcomes])


def _rate(ok: list[bool]) -> float | None:
    return float(np.mean(ok)) if ok else None


def run_tune(cfg: Config, ws: Workspace, runner: ValRunner | None = None) -> tuple[Choices, dict, list[dict]]:
    """The val search of the module docstring -> (choices, metrics, trial rows);
    ``runner``: the ValRunner (tests pass one with known outcomes). Every round runs on one
    pool of ``tune.processes`` workers."""
    if runner is not None:
        return _search(cfg, runner)
    with Workers(cfg.tune.processes) as workers:
        return _search(cfg, ValRunner(cfg, ws, workers))


def _search(cfg: Config, vr: ValRunner) -> tuple[Choices, dict, list[dict]]:
    tc, tu = cfg.transfer, cfg.tune
    rows = vr.rows()
    surfaces = sorted({tc.rows[r].surface for r in rows})
    rule0 = {s: "cloud" if s in tc.opening.surfaces else "own" for s in surfaces}
    sel = {s: Select(tc.select).value for s in surfaces}  # the read-out in force (step 4 may change it)
    fit0 = {
        s: (ScalePrior(tc.fit.scale_prior).value, tc.fit.sphere_radius, tc.fit.prune_keep) for s in surfaces
    }
    evidence: dict[str, dict] = {
        "pattern": {},
        "scale_prior": {},
        "scale_prior_by_row": {},
        "sphere_radius": {},
        "sphere_radius_by_row": {},
        "prune_keep": {},
        "opening": {},
        "select": {},
        "max_fit_error": {},
        "nocs_opening": {},
        "nocs_opening_by_yaw_error": {},
    }

    def setting(row: str, pattern: str, prior=None, radius=None, keep=None) -> Setting:
        p0, r0, k0 = fit0[tc.rows[row].surface]
        return Setting(
            pattern,
            p0 if prior is None else prior,
            r0 if radius is None else radius,
            k0 if keep is None else keep,
        )

    # 1. pattern per row, at the configured fit
    options = {r: ["ring"] + (["location"] if vr.locations(r) - {"ring"} else []) for r in rows}
    vr.run([(r, setting(r, p)) for r in rows for p in options[r]])
    patterns = {}
    for r in rows:
        s = tc.rows[r].surface
        ev = {
            p: summary(vr.outcomes(r, setting(r, p)), rule0[s], tc.max_fit_error, sel[s]) for p in options[r]
        }
        evidence["pattern"][r] = ev
        patterns[r] = pick(ev, "ring", tu.min_gain)

    def pooled(surface: str, make, rule: str, max_err: float, select: str | None = None) -> dict:
        outs = [o for r in rows if tc.rows[r].surface == surface for o in vr.outcomes(r, make(r))]
        return summary(outs, rule, max_err, sel[surface] if select is None else select)

    # 2. scale prior per surface; 3. sphere radius per surface; 4. prune_keep per surface
    # (each step's fits in one batch)
    srows = {s: [r for r in rows if tc.rows[r].surface == s] for s in surfaces}
    priors_tried = [ScalePrior(p).value for p in tu.scale_prior]
    vr.run([(r, setting(r, patterns[r], prior=p)) for r in rows for p in priors_tried])
    prior, row_prior = {}, {}
    for s in surfaces:
        ev = {
            p: pooled(s, lambda r, p=p: setting(r, patterns[r], prior=p), rule0[s], tc.max_fit_error)
            for p in priors_tried
        }
        evidence["scale_prior"][s] = ev
        prior[s] = pick(ev, fit0[s][0], tu.min_gain)
        for r in srows[s]:
            by_row = {
                p: summary(
                    vr.outcomes(r, setting(r, patterns[r], prior=p)), rule0[s], tc.max_fit_error, sel[s]
                )
                for p in priors_tried
            }
            evidence["scale_prior_by_row"][r] = by_row
            row_prior[r] = pick(by_row, prior[s], tu.row_margin)

    def at_prior(r: str, **kw) -> Setting:
        return setting(r, patterns[r], prior=row_prior[r], **kw)

    vr.run([(r, at_prior(r, radius=x)) for r in rows for x in tu.sphere_radius])
    radius, row_radius = {}, {}
    for s in surfaces:
        ev = {
            x: pooled(s, lambda r, x=x: at_prior(r, radius=x), rule0[s], tc.max_fit_error)
            for x in tu.sphere_radius
        }
        evidence["sphere_radius"][s] = {f"{x:g}": v for x, v in ev.items()}
        radius[s] = pick(ev, fit0[s][1], tu.min_gain)
        for r in srows[s]:
            by_row = {
                x: summary(vr.outcomes(r, at_prior(r, radius=x)), rule0[s], tc.max_fit_error, sel[s])
                for x in tu.sphere_radius
            }
            evidence["sphere_radius_by_row"][r] = {f"{x:g}": v for x, v in by_row.items()}
            row_radius[r] = pick(by_row, radius[s], tu.row_margin)
    vr.run(
        [
            (r, at_prior(r, radius=row_radius[r], keep=k))
            for s in surfaces
            for r in srows[s]
            for k in tu.prune_keep
        ]
    )
    # prune_keep and the read-out together: the feasible read-out looks among the kept candidates
    keep = {}
    for s in surfaces:
        ev = {
            (k, x.value): pooled(
                s,
                lambda r, k=k: at_prior(r, radius=row_radius[r], keep=k),
                rule0[s],
                tc.max_fit_error,
                x.value,
            )
            for k in tu.prune_keep
            for x in Select
        }
        evidence["prune_keep"][s] = {str(k): v for (k, x), v in ev.items() if x == sel[s]}
        evidence["select"][s] = {f"keep{k}/{x}": v for (k, x), v in ev.items()}
        keep[s], sel[s] = pick(ev, (fit0[s][2], sel[s]), tu.min_gain)

    def final(r: str) -> Setting:
        return setting(r, patterns[r], row_prior[r], row_radius[r], keep[tc.rows[r].surface])

    # the rows that keep their own value (steps 2 and 3): only what differs from the surface's
    row_fit = {}
    for r in rows:
        s = tc.rows[r].surface
        own = {"scale_prior": row_prior[r], "sphere_radius": row_radius[r]}
        surface_value = {"scale_prior": prior[s], "sphere_radius": radius[s]}
        diff = {k: v for k, v in own.items() if v != surface_value[k]}
        if diff:
            row_fit[r] = {k: str(v) if k == "scale_prior" else float(v) for k, v in diff.items()}

    # 5. opening rule per surface (the same fits, lifted with each opening)
    rules = {}
    for s in surfaces:
        ev = {rule: pooled(s, final, rule, tc.max_fit_error) for rule in ("own", "cloud")}
        evidence["opening"][s] = ev
        rules[s] = pick(ev, rule0[s], tu.min_gain)

    # 6. the acceptance threshold per surface, over its rows
    max_err = {}
    for s in surfaces:
        outs_s = [o for r in srows[s] for o in vr.outcomes(r, final(r))]
        ev = {t: summary(outs_s, rules[s], t, sel[s]) for t in tu.max_fit_error}
        evidence["max_fit_error"][s] = {f"{t:g}": v for t, v in ev.items()}
        max_err[s] = float(pick(ev, tc.max_fit_error, tu.min_gain))

    # 7. NOCS's opening rule per surface, on NOCS's own val trials (pooled over yaw errors)
    nocs = vr.nocs_outcomes(rows)
    nocs_rules = {}
    for s in surfaces:
        outs_s = [o for r in srows[s] for o in nocs[r]]
        ev = {
            rule: success_summary([o.success[rule] for o in outs_s], [o.motion_cm[rule] for o in outs_s])
            for rule in ("own", "cloud")
        }
        evidence["nocs_opening"][s] = ev
        evidence["nocs_opening_by_yaw_error"][s] = {
            rule: {
                f"{e:g}": _rate([o.success[rule] for o in outs_s if o.yaw_error_deg == e])
                for e in tc.nocs.yaw_errors_deg
            }
            for rule in ("own", "cloud")
        }
        nocs_rules[s] = pick(ev, "cloud" if s in tc.opening.nocs_surfaces else "own", tu.min_gain)

    choices = Choices(
        patterns=patterns,
        surfaces={
            s: {
                "scale_prior": str(prior[s]),
                "sphere_radius": float(radius[s]),
                "prune_keep": int(keep[s]),
            }
            for s in surfaces
        },
        row_fit=row_fit,
        max_fit_error=max_err,
        cloud_opening_surfaces=[s for s in surfaces if rules[s] == "cloud"],
        nocs_cloud_opening_surfaces=[s for s in surfaces if nocs_rules[s] == "cloud"],
        select=dict(sel),
    )
    per_row = {
        r: {
            **summary(
                vr.outcomes(r, final(r)),
                rules[tc.rows[r].surface],
                max_err[tc.rows[r].surface],
                sel[tc.rows[r].surface],
            ),
            "setting": final(r).label(),
            "select": sel[tc.rows[r].surface],
        }
        for r in rows
    }
    metrics = {
        "split": "val",
        "objects": {r: vr.objects(r) for r in rows},
        "yaws": vr.yaws,
        "min_gain": tu.min_gain,
        "settings_tried": len(vr.cache),
        "chosen": choices.to_json(),
        "rows": per_row,
        "evidence": evidence,
    }
    trials = [
        {
            "row": r,
            "setting": st.label(),
            "object": o.obj,
            "yaw_index": o.yaw_index,
            "fit_error": o.fit_error if np.isfinite(o.fit_error) else None,
            "success_own_opening": o.success["own"],
            "success_cloud_opening": o.success["cloud"],
            # the select: feasible read-out where it is another candidate's grasp
            **{
                f"feasible_{rule}_opening": {
                    "fit_error": err if np.isfinite(err) else None,
                    "success": ok,
                }
                for rule, (err, ok, _) in o.feasible.items()
            },
        }
        for (r, st), outs_ in vr.cache.items()
        for o in outs_
    ]
    return choices, metrics, trials
