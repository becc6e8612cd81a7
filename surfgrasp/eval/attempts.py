"""Lift trials of grasps on scanned objects (stages `evaluate` and `tune`).

Each trial places the object exactly as it was scanned (same yaw, same settling) and
executes the grasp given in the object's frame, ``T_O_G = inv(T_W_O_scan) T_W_G``. An
attempt without a grasp is not simulated. Trials run in worker processes; each is
self-contained and deterministic, so results do not depend on the number of processes.
Every method's trial on one object and yaw draws the same mass and friction (the trial's
seed comes from the object and yaw), and an attempt that names the part its row asks for
(``surface``) succeeds only when the grasp is on it (eval/parts.py).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from surfgrasp.artifacts import Workspace, object_seed
from surfgrasp.eval.parts import object_on_part
from surfgrasp.geometry.transforms import invert_T
from surfgrasp.objects.io import read_object
from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.lift import LiftResult
from surfgrasp.sim.parallel import TrialSpec, run_trials

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Attempt:
    """One method's grasp for one object of one Table 3 row."""

    row: str
    obj: str
    method: str
    T_W_G: np.ndarray | None  # None: the method gave no grasp
    opening_m: float
    T_W_O: np.ndarray  # the object's pose when it was scanned
    yaw_rad: float  # the yaw it was placed at
    yaw_index: int = 0  # which of the object's scanned yaws
    surface: str | None = None  # the part the row asks for (None: any part counts)


def trial_seed(sim_cfg: SimConfig, obj: str, yaw_index: int) -> int:
    """Seed of the trials on one object's ``yaw_index``-th scan: its mass and friction."""
    return object_seed(sim_cfg.trial_seed, f"{obj}/lift{yaw_index}")


def trial_specs(
    attempts: list[Attempt], ws: Workspace, sim_cfg: SimConfig, record_every: int
) -> list[TrialSpec | None]:
    """Trial inputs per attempt (None where there is no grasp); objects loaded once each."""
    objects, specs = {}, []
    for a in attempts:
        if a.T_W_G is None:
            specs.append(None)
            continue
        if a.obj not in objects:
            objects[a.obj] = read_object(ws.object_dir(a.obj))
        T_O_G = invert_T(a.T_W_O) @ a.T_W_G
        # Trajectories (for the trace) of each object's first yaw only: the trace stays small.
        specs.append(
            TrialSpec(
                objects[a.obj],
                a.opening_m,
                T_O_G=T_O_G,
                yaw_rad=a.yaw_rad,
                seed=trial_seed(sim_cfg, a.obj, a.yaw_index),
                sim_cfg=sim_cfg,
                record_every=record_every if a.yaw_index == 0 else 0,
            )
        )
    return specs


def trial_key(a: Attempt, spec: TrialSpec) -> tuple:
    """What a trial's outcome depends on: the same key, the same deterministic result."""
    T_O_G = np.asarray(spec.T_O_G, dtype=np.float64)
    return (
        a.obj,
        a.T_W_O.tobytes(),
        T_O_G.tobytes(),
        spec.opening_m,
        spec.yaw_rad,
        spec.seed,
        spec.record_every,
    )


def run_attempts(
    attempts: list[Attempt],
    ws: Workspace,
    sim_cfg: SimConfig,
    processes: int,
    record_every: int = 0,
    workers: Any = None,
) -> list[LiftResult | None]:
    """One result per attempt (None: no grasp). Attempts with the same grasp on the same scan
    (``ours-yaw0`` is ``ours`` on the first yaw; ``ours-ring`` is ``ours`` on a row where val
    chose the ring) are simulated once: trials are deterministic. ``workers``: a pool the
    caller keeps (:func:`surfgrasp.sim.parallel.run_trials`)."""
    specs = trial_specs(attempts, ws, sim_cfg, record_every)
    keys = [None if s is None else trial_key(a, s) for a, s in zip(attempts, specs)]
    unique: dict[tuple, TrialSpec] = {}
    for k, s in zip(keys, specs):
        if k is not None and s is not None and k not in unique:
            unique[k] = s
    log.info(
        "evaluate: %d lift trials (%d attempts without a grasp, %d repeats of a trial) on %d processes",
        len(unique),
        keys.count(None),
        len(keys) - keys.count(None) - len(unique),
        processes,
    )
    by_key = dict(zip(unique, run_trials(list(unique.values()), processes=processes, workers=workers)))
    results = [None if k is None else by_key[k] for k in keys]
    return [
        r if r is None or a.surface is None or s is None else judge_part(r, a.surface, s, sim_cfg)
        for a, s, r in zip(attempts, specs, results)
    ]


def judge_part(result: LiftResult, surface: str, spec: TrialSpec, sim_cfg: SimConfig) -> LiftResult:
    """``result`` with its part check (SimConfig.check_parts, parts): a grasp that lifted
    off the ``surface`` part fails as ``off_part``."""
    if not sim_cfg.check_parts:
        return result
    on = object_on_part(sim_cfg.parts, surface, np.asarray(spec.T_O_G), spec.obj)
    return replace(
        result,
        on_part=on,
        success=result.lifted and on,
        failure="off_part" if result.lifted and not on else result.failure,
    )
