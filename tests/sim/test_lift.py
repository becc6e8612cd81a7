"""Lift test: good grasps lift, grasps beside or above the object fail, runs repeat exactly."""

import dataclasses

import numpy as np
import pytest

from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.lift import run_lift_trial
from surfgrasp.sim.parallel import TrialSpec, run_trials
from surfgrasp.sim.poses import grasp_frame
from surfgrasp.sim.primitives import box_object, simple_mug

BOX = box_object((0.06, 0.08, 0.10))
# Side grasp: approach along -y of O onto the +y face's edge region, close across x (6 cm).
SIDE = grasp_frame(approach=(0, -1, 0), closing=(1, 0, 0), origin=(0, 0.02, 0.06))
BESIDE = grasp_frame(approach=(0, -1, 0), closing=(1, 0, 0), origin=(0.10, 0.02, 0.06))
OPENING = 0.07  # 6 cm box + 5 mm clearance per side
ABOVE = grasp_frame(approach=(0, -1, 0), closing=(1, 0, 0), origin=(0, 0.02, 0.20))

pytestmark = pytest.mark.sim


@pytest.mark.parametrize("approach_collisions", [True, False])
@pytest.mark.parametrize("yaw", [0.0, 2.0])
def test_side_grasp_lifts_box(yaw, approach_collisions):
    cfg = SimConfig(approach_collisions=approach_collisions)
    r = run_lift_trial(BOX, OPENING, T_O_G=SIDE, yaw_rad=yaw, sim_cfg=cfg)
    assert r.success, r
    assert r.post_grasp_motion_cm < 0.5
    assert r.lifted_height_m > 0.9 * cfg.lift_height_m
    # The gap is the box width plus PyBullet's 1 mm convex margin on each of 4 surfaces.
    assert r.finger_gap_m == pytest.approx(0.06, abs=0.006)


@pytest.mark.parametrize("T_O_G", [BESIDE, ABOVE], ids=["beside", "above"])
def test_grasp_on_air_fails(T_O_G):
    r = run_lift_trial(BOX, OPENING, T_O_G=T_O_G)
    assert not r.success
    assert r.failure == "closed_on_air"
    assert r.lifted_height_m < 0.01


def test_world_frame_grasp_matches_object_frame_grasp():
    a = run_lift_trial(BOX, OPENING, T_O_G=SIDE, yaw_rad=0.5)
    b = run_lift_trial(BOX, OPENING, T_W_G=np.array(a.T_W_G), yaw_rad=0.5)
    assert a == b


def test_same_grasp_same_outcome_bit_for_bit():
    a = run_lift_trial(BOX, OPENING, T_O_G=SIDE, yaw_rad=0.3)
    b = run_lift_trial(BOX, OPENING, T_O_G=SIDE, yaw_rad=0.3)
    assert dataclasses.asdict(a) == dataclasses.asdict(b)


def test_parallel_equals_serial():
    trials = [
        TrialSpec(BOX, OPENING, T_O_G=T, yaw_rad=y)
        for T, y in [(SIDE, 0.0), (BESIDE, 0.5), (SIDE, 1.0), (ABOVE, 0.0)]
    ]
    serial = run_trials(trials, processes=1)
    parallel = run_trials(trials, processes=2)
    assert serial == parallel
    assert [r.success for r in serial] == [True, False, True, False]


def _simple_mug_grasps():
    """A mug from convex primitives with its handle grasp (approach along +y, one finger
    through the hole, closing across the outer handle bar) and rim grasp (from above,
    across the wall opposite the handle); openings include 5 mm clearance per side."""
    mug = simple_mug()
    bar_x = 0.035 + 0.005 + 0.03
    handle = grasp_frame(approach=(0, 1, 0), closing=(1, 0, 0), origin=(bar_x, 0, 0.045))
    rim = grasp_frame(approach=(0, 0, -1), closing=(1, 0, 0), origin=(-0.032, 0, 0.078))
    return mug, {"handle": (handle, 0.022), "rim": (rim, 0.016)}


def _generated_mug_grasps():
    from surfgrasp.objects.registry import generate_object

    model = generate_object("mug", 0)
    return model, {k: (g.T_obj_grasp, g.opening_m) for k, g in model.grasps.items()}


@pytest.mark.parametrize("grasp", ["handle", "rim"])
@pytest.mark.parametrize(
    "source", [_simple_mug_grasps, _generated_mug_grasps], ids=["simple_mug", "generated_mug"]
)
def test_mug_grasps_lift_the_mug(source, grasp):
    mug, grasps = source()
    T_O_G, opening = grasps[next(k for k in grasps if grasp in k)]
    r = run_lift_trial(mug, opening, T_O_G=T_O_G, yaw_rad=0.7)
    assert r.success, r
    assert r.post_grasp_motion_cm < 1.0


def test_mug_handle_grasp_shifted_off_the_handle_fails():
    mug, grasps = _simple_mug_grasps()
    T_O_G, opening = grasps["handle"]
    shifted = T_O_G.copy()
    shifted[0, 3] += 0.05  # 5 cm further out along x: beyond the handle
    assert not run_lift_trial(mug, opening, T_O_G=shifted).success
