"""Stage `evaluate`: lift-test every transferred grasp in PyBullet (paper Table 3).

Each trial places the test object exactly as it was scanned (same yaw, same settling) and
executes the grasp given in the object's frame, ``T_O_G = inv(T_W_O_scan) T_W_G``.
A method that produced no grasp for an object (fit error over the threshold) counts as a
failure without simulating. Trials run in worker processes; each is self-contained and
deterministic, so the metrics do not depend on the number of processes.
"""

from __future__ import annotations

import logging
from collections import defaultdict

import numpy as np
import trimesh

from surfgrasp.artifacts import Workspace, read_grasps
from surfgrasp.eval.attempts import Attempt, run_attempts, trial_specs  # noqa: F401 (the stage's API)
from surfgrasp.eval.stats import success_summary
from surfgrasp.sim.lift import LiftResult

log = logging.getLogger(__name__)


def load_attempts(ws: Workspace) -> list[Attempt]:
    """artifacts/transfer/grasps.json as attempts; rejected fits carry no grasp."""
    return [
        Attempt(
            g["row"],
            g["object"],
            g["method"],
            np.asarray(g["T_world_grasp"], float) if g["accepted"] else None,
            float(g["opening_m"]),
            np.asarray(g["T_world_object"], float),
            float(g["yaw_rad"]),
            int(g.get("yaw_index", 0)),
            g["surface"],  # the row's surface type: the part a trial must hold
        )
        for g in read_grasps(ws)
    ]


def method_key(method: str) -> str:
    """Metrics keys of the issue: ``nocs-20`` for the NOCS baseline with 20 deg yaw error."""
    if method.startswith("nocs_") and method.endswith("deg"):
        return f"nocs-{round(float(method[5:-3]))}"
    return method


# ``ours`` on the first yaw of each object only: the trials the ablations run on (transfer.py)
OURS_ABLATION_KEY = "ours-yaw0"


def summarise(
    attempts: list[Attempt], results: list[LiftResult | None], lenient: list[LiftResult | None] | None = None
) -> dict:
    """metrics/evaluate.json: per row, per method: success (lifted, carried and on the
    row's part) rate, Wilson CI over trials, motion, n (n = trials = objects x yaws; the
    ablations and ``ours-yaw0``: objects x 1), the object-level rate and interval
    (``object_*``, ``n_objects``: eval/stats.py object_interval), and beside it
    ``lift_rate`` (lifted and carried, any part) and ``on_part_rate`` (the grasp on the
    part, lifted or not); with ``lenient`` (the same attempts under ``sim=lenient``) also
    ``lenient``: its success summary."""
    groups: dict[tuple[str, str], list[int]] = defaultdict(list)
    for i, a in enumerate(attempts):
        groups[(a.row, method_key(a.method))].append(i)
        if a.method == "ours" and a.yaw_index == 0:
            groups[(a.row, OURS_ABLATION_KEY)].append(i)

    def summary(rs: list[LiftResult | None], idx: list[int]) -> dict:
        ok = [bool(rs[i] and rs[i].success) for i in idx]
        motion = [rs[i].post_grasp_motion_cm if rs[i] else 0.0 for i in idx]
        return success_summary(ok, motion, [attempts[i].obj for i in idx])

    out: dict[str, dict] = {}
    for (row, method), idx in sorted(groups.items()):
        cell = summary(results, idx)
        n = max(1, len(idx))
        cell["lift_rate"] = sum(bool(results[i] and results[i].lifted) for i in idx) / n
        cell["on_part_rate"] = sum(bool(results[i] and results[i].on_part is not False) for i in idx) / n
        if lenient is not None:
            cell["lenient"] = summary(lenient, idx)
        out.setdefault(row, {})[method] = cell
    return out


def trial_rows(
    attempts: list[Attempt], results: list[LiftResult | None], lenient: list[LiftResult | None] | None = None
) -> list[dict]:
    """Per-trial outcomes for artifacts/evaluate/trials.json: success and its parts (lifted
    and carried, on the part), the trial's drawn mass and friction, the transport's slip and
    swing, and with ``lenient`` the success under ``sim=lenient``."""
    rows = []
    for i, (a, r) in enumerate(zip(attempts, results)):
        row = {
            "row": a.row,
            "object": a.obj,
            "yaw_index": a.yaw_index,
            "method": method_key(a.method),
            "success": bool(r and r.success),
            "failure": r.failure if r else "no_grasp",
            "lifted": bool(r and r.lifted),
            "on_part": r.on_part if r else None,
            "post_grasp_motion_cm": r.post_grasp_motion_cm if r else None,
            "lifted_height_m": r.lifted_height_m if r else None,
            "mass_kg": r.mass_kg if r else None,
            "friction": r.lateral_friction if r else None,
            "transport_slip_cm": r.transport_slip_cm if r else None,
            "transport_swing_deg": r.transport_swing_deg if r else None,
        }
        if lenient is not None:
            row["lenient_success"] = bool(lenient[i] and lenient[i].success)
        rows.append(row)
    return rows


def trace_trials(
    trace, attempts: list[Attempt], results: list[LiftResult | None], ws: Workspace, points: int
) -> None:
    """Each trial's object (surface points) and hand over simulated time."""
    samples: dict[str, np.ndarray] = {}
    for a, r in zip(attempts, results):
        if r is None or not r.trajectory:
            continue
        if a.obj not in samples:
            mesh = trimesh.load(ws.mesh_file(a.obj), force="mesh", process=False)
            samples[a.obj] = trimesh.sample.sample_surface(mesh, points, seed=0)[0]
        base = f"world/trials/{a.row}/{method_key(a.method)}/{a.obj}/yaw{a.yaw_index}"
        trace.text(f"{base}/outcome", "success" if r.success else f"failure: {r.failure}", static=True)
        trace.points(f"{base}/object/surface", samples[a.obj], static=True, radius=0.0015)
        trace.frame(f"{base}/hand/axes", np.eye(4), length=0.04, static=True)
        for t, T_W_O, T_W_hand in r.trajectory:
            trace.time("sim_time", t)
            trace.pose(f"{base}/object", np.asarray(T_W_O))
            trace.pose(f"{base}/hand", np.asarray(T_W_hand))
