"""Stage `evaluate`: attempts -> lift trials -> Table 3 metrics."""

import numpy as np
import pytest

from surfgrasp.artifacts import Workspace
from surfgrasp.geometry.transforms import make_T
from surfgrasp.objects.io import write_object
from surfgrasp.objects.registry import generate_object
from surfgrasp.pipeline.evaluate import Attempt, method_key, run_attempts, summarise, trial_rows
from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.lift import LiftResult


def fake_result(success: bool, motion: float) -> LiftResult:
    return LiftResult(
        success,
        motion,
        0.0,
        0.2 if success else 0.0,
        0.01,
        (success, success),
        "" if success else "dropped",
        10,
    )


def test_method_keys_follow_the_metrics_names():
    assert method_key("nocs_20deg") == "nocs-20" and method_key("nocs_0.0deg") == "nocs-0"
    assert method_key("ours") == "ours"


def test_summary_per_row_and_method_counts_missing_grasps_as_failures():
    eye = np.eye(4)
    attempts = [Attempt("mugs-handle", f"m{i}", "ours", eye, 0.03, eye, 0.0) for i in range(3)]
    attempts.append(Attempt("mugs-handle", "m3", "ours", None, 0.03, eye, 0.0))
    attempts.append(Attempt("mugs-handle", "m0", "nocs_20deg", eye, 0.03, eye, 0.0))
    results = [
        fake_result(True, 0.2),
        fake_result(True, 0.4),
        fake_result(False, 3.0),
        None,
        fake_result(False, 1.0),
    ]
    metrics = summarise(attempts, results)
    ours = metrics["mugs-handle"]["ours"]
    assert ours["n"] == 4 and ours["success_rate"] == pytest.approx(0.5)
    assert ours["post_grasp_motion_cm"] == pytest.approx(0.3)
    assert metrics["mugs-handle"]["nocs-20"]["success_rate"] == 0.0
    assert [r["failure"] for r in trial_rows(attempts, results)][3] == "no_grasp"


@pytest.mark.slow
@pytest.mark.sim
def test_serial_and_parallel_evaluation_agree(tmp_path):
    ws = Workspace(tmp_path)
    attempts = []
    for family, surface, seed in [("mug", "handle", 0), ("box", "cylinder", 1)]:
        obj = generate_object(family, seed, name=f"{family}_{seed}")
        write_object(obj, ws.object_dir(obj.name))
        g = obj.grasps[surface]
        T_W_O = np.eye(4)  # placed at yaw 0: the world frame is the object frame
        attempts.append(Attempt("row", obj.name, "ours", g.T_obj_grasp, g.opening_m, T_W_O, 0.0))
        beside = make_T(np.eye(3), [0.0, 0.0, 0.0])
        beside[:3, 3] = [0.3, 0.3, 0.05]
        attempts.append(Attempt("row", obj.name, "naive", g.T_obj_grasp @ beside, g.opening_m, T_W_O, 0.0))
    serial = run_attempts(attempts, ws, SimConfig(), processes=1)
    parallel = run_attempts(attempts, ws, SimConfig(), processes=2)
    assert summarise(attempts, serial) == summarise(attempts, parallel)
    assert [r.success for r in serial] == [True, False, True, False]


def test_a_repeated_trial_is_simulated_once(tmp_path, monkeypatch):
    """ours-yaw0 repeats ours on the first yaw: the same grasp on the same scan runs once and
    both attempts get its result; a different grasp or yaw is its own trial."""
    import surfgrasp.eval.attempts as attempts_mod

    ws = Workspace(tmp_path)
    obj = generate_object("mug", 0, name="mug_0")
    write_object(obj, ws.object_dir(obj.name))
    g = obj.grasps["handle"]
    moved = g.T_obj_grasp.copy()
    moved[0, 3] += 0.01
    T_W_O = np.eye(4)
    attempts = [
        Attempt("mugs-handle", obj.name, "ours", g.T_obj_grasp, g.opening_m, T_W_O, 0.0),
        Attempt("mugs-handle", obj.name, "ours-yaw0", g.T_obj_grasp, g.opening_m, T_W_O, 0.0),
        Attempt("mugs-handle", obj.name, "naive", moved, g.opening_m, T_W_O, 0.0),
        Attempt("mugs-handle", obj.name, "ours", g.T_obj_grasp, g.opening_m, T_W_O, 0.5, 1),
        Attempt("mugs-handle", obj.name, "candidates-only", None, g.opening_m, T_W_O, 0.0),
    ]
    simulated = []

    def fake_run_trials(specs, processes, workers=None):
        simulated.extend(specs)
        return [fake_result(i % 2 == 0, float(i)) for i in range(len(specs))]

    monkeypatch.setattr(attempts_mod, "run_trials", fake_run_trials)
    results = run_attempts(attempts, ws, SimConfig(), processes=1)
    assert len(simulated) == 3
    assert results[0] is results[1] and results[4] is None
    assert [r.post_grasp_motion_cm for r in results[:4]] == [0.0, 0.0, 1.0, 2.0]
