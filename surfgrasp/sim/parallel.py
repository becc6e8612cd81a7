"""Parallel lift evaluation: one fresh PyBullet client per trial, results in input order."""

import multiprocessing as mp
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.lift import LiftResult, run_lift_trial


@dataclass
class TrialSpec:
    """Inputs of one run_lift_trial call (picklable, sent to worker processes)."""

    obj: object
    """SimObject, objects.ObjectModel or (mesh, parts), geometry in the object frame O."""
    opening_m: float
    """Finger gap before the approach, clearance included (metres)."""
    T_O_G: np.ndarray | None = None
    """(4, 4) grasp in the object frame; exclusive with T_W_G."""
    T_W_G: np.ndarray | None = None
    """(4, 4) grasp in the world frame; exclusive with T_O_G."""
    yaw_rad: float = 0.0
    """Object yaw about +z of W at placement."""
    seed: int = 0
    """Seed of the placement jitter."""
    sim_cfg: SimConfig = field(default_factory=SimConfig)
    record_every: int = 0
    """Record object and hand poses every this many steps (0: no trajectory)."""


def run_trial(spec: TrialSpec) -> LiftResult:
    """Run one TrialSpec (module-level so worker processes can unpickle it)."""
    return run_lift_trial(
        spec.obj,
        spec.opening_m,
        T_O_G=spec.T_O_G,
        T_W_G=spec.T_W_G,
        yaw_rad=spec.yaw_rad,
        sim_cfg=spec.sim_cfg,
        seed=spec.seed,
        record_every=spec.record_every,
    )


def run_trials(
    trials: list[TrialSpec], processes: int = 1, start_method: str = "spawn", workers: Any = None
) -> list[LiftResult]:
    """Run lift trials serially (processes <= 1) or in a process pool; the results are in
    input order and identical either way (each trial is self-contained and deterministic).
    spawn is the default because forking a process that holds open3d/torch threads is
    unsafe. ``workers``: a pool kept by the caller (anything with ``map(fn, items)``, e.g.
    surfgrasp.transfer.pool.Workers) instead of a new one."""
    if workers is not None:
        return workers.map(run_trial, trials)
    if processes <= 1 or len(trials) <= 1:
        return [run_trial(t) for t in trials]
    ctx = mp.get_context(start_method)
    with ctx.Pool(min(processes, len(trials))) as pool:
        return pool.map(run_trial, trials, chunksize=1)
