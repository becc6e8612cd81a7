"""The lift test as a robot meets it: the row's part, drawn mass and friction, a transport.

Every trial here runs the project's default physics (params.yaml's ``sim``), so the tests
check the settings the pipeline evaluates with, not a test-only variant.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from surfgrasp.artifacts import GraspSpec
from surfgrasp.config.compose import load_params
from surfgrasp.eval.attempts import Attempt, judge_part
from surfgrasp.eval.parts import on_part, turned_about
from surfgrasp.objects.grasps import grasp_frame
from surfgrasp.objects.registry import generate_object
from surfgrasp.pipeline.evaluate import summarise, trial_rows
from surfgrasp.sim.config import PartKind, PartRegion
from surfgrasp.sim.lift import run_lift_trial
from surfgrasp.sim.parallel import TrialSpec
from surfgrasp.sim.primitives import box_object
from surfgrasp.sim.scene import SimObject

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def project():
    return load_params(Path(__file__).parents[2] / "params.yaml")


@pytest.fixture(scope="module")
def mug():
    return generate_object("mug", 3)


def test_a_rim_grasp_that_lifts_a_mug_fails_its_handle_row(project, mug):
    sim = project.sim
    rim = mug.grasps["rim"]
    spec = TrialSpec(mug, rim.opening_m, T_O_G=rim.T_obj_grasp, sim_cfg=sim, seed=5)
    lifted = run_lift_trial(mug, rim.opening_m, T_O_G=rim.T_obj_grasp, sim_cfg=sim, seed=5)
    assert lifted.lifted and lifted.success  # it holds the mug ...
    on_handle_row = judge_part(lifted, "handle", spec, sim)
    assert not on_handle_row.success and on_handle_row.on_part is False
    assert on_handle_row.failure == "off_part"
    on_rim_row = judge_part(lifted, "rim", spec, sim)  # ... and is a rim grasp
    assert on_rim_row.success and on_rim_row.on_part is True
    # the lenient variant does not look at the part
    assert judge_part(lifted, "handle", spec, project.evaluate.lenient).success


def test_part_regions_of_the_three_surfaces(project, mug):
    parts = project.sim.parts
    handle, rim = mug.grasps["handle"], mug.grasps["rim"]
    h = float(mug.mesh.bounds[1][2])
    assert on_part(parts["handle"], handle.T_obj_grasp, handle, h)
    # the hand's 180 deg symmetry about its approach axis is the same grasp
    flipped = handle.T_obj_grasp @ np.diag([-1.0, -1.0, 1.0, 1.0])
    assert on_part(parts["handle"], flipped, handle, h)
    moved = handle.T_obj_grasp.copy()
    moved[2, 3] += 1.5 * parts["handle"].position_tol_m
    assert not on_part(parts["handle"], moved, handle, h)
    # a rim is rotationally symmetric: the expert grasp turned about the axis stays on it
    for angle in (0.7, 2.0, -2.8):
        assert on_part(parts["rim"], turned_about(rim.T_obj_grasp, (0.0, 0.0), angle), rim, h)
    assert not on_part(parts["rim"], handle.T_obj_grasp, rim, h)
    # the side: a horizontal approach between the height fractions, not from above
    side = PartRegion(kind=PartKind.side, angle_tol_deg=45.0, height_fracs=[0.1, 0.9])
    assert on_part(side, grasp_frame((0, 0, 0.5 * h), (1, 0, 0), (0, 1, 0)), None, h)
    assert not on_part(side, grasp_frame((0, 0, 0.95 * h), (1, 0, 0), (0, 1, 0)), None, h)
    assert not on_part(side, grasp_frame((0, 0, 0.5 * h), (0, 0, -1), (0, 1, 0)), None, h)


def test_headphones_rims_are_both_ear_cups(project):
    phones = generate_object("headphones", 0)
    rim = phones.grasps["rim"]
    (d, _), (d2, _) = rim.rim_axes_xy
    assert d == -d2 and d > 0
    region = project.sim.parts["rim"]
    h = float(phones.mesh.bounds[1][2])
    # the mirror image of the grasp on the other cup's rim (a turn by pi about the band's axis)
    other = turned_about(rim.T_obj_grasp, (0.0, 0.0), np.pi)
    assert on_part(region, other, rim, h)
    single = GraspSpec(rim.T_obj_grasp, rim.opening_m, [[d, 0.0]])
    assert not on_part(region, other, single, h)


def test_mass_and_friction_are_drawn_per_trial_from_the_seed_and_recorded(project, mug):
    sim = project.sim
    g = mug.grasps["handle"]
    a, again, b = (
        run_lift_trial(mug, g.opening_m, T_O_G=g.T_obj_grasp, sim_cfg=sim, seed=s) for s in (1, 1, 2)
    )
    assert (a.mass_kg, a.lateral_friction, a.success) == (
        again.mass_kg,
        again.lateral_friction,
        again.success,
    )
    assert a.mass_kg != b.mass_kg and a.lateral_friction != b.lateral_friction
    lo, hi = sim.materials["mug"].density_kg_m3
    for r in (a, b):
        assert lo * mug.mesh.volume <= r.mass_kg <= hi * mug.mesh.volume
        assert sim.object_friction[0] <= r.lateral_friction <= sim.object_friction[1]
    # a mug weighs what a ceramic mug does, not the old fixed 0.25 kg
    assert 0.25 < a.mass_kg < 0.6
    att = Attempt("mugs-handle", "mug_0003", "ours", g.T_obj_grasp, g.opening_m, np.eye(4), 0.0, 0, "handle")
    row = trial_rows([att], [a])[0]
    assert row["mass_kg"] == a.mass_kg and row["friction"] == a.lateral_friction
    assert row["transport_slip_cm"] is not None and row["transport_swing_deg"] is not None


def test_a_heavy_bar_held_far_from_its_centre_of_mass_fails_and_near_it_passes(project):
    bar = box_object((0.30, 0.03, 0.04))
    heavy = SimObject(bar.mesh, bar.collision_parts, "bar")  # no family: object_mass_kg
    sim = dataclasses.replace(project.sim, object_mass_kg=0.8)
    near = run_lift_trial(heavy, 0.05, T_O_G=grasp_frame((0.0, 0, 0.03), (0, 0, -1), (0, 1, 0)), sim_cfg=sim)
    far = run_lift_trial(heavy, 0.05, T_O_G=grasp_frame((0.13, 0, 0.03), (0, 0, -1), (0, 1, 0)), sim_cfg=sim)
    assert near.success and near.transport_swing_deg < sim.max_swing_deg
    assert not far.success and far.failure != "closed_on_air"
    # under the lenient physics (panda.urdf's torsional pad friction) the far pinch holds
    lenient = dataclasses.replace(project.evaluate.lenient, object_mass_kg=0.8)
    held = run_lift_trial(
        heavy, 0.05, T_O_G=grasp_frame((0.13, 0, 0.03), (0, 0, -1), (0, 1, 0)), sim_cfg=lenient
    )
    assert held.success


def test_the_default_evaluation_senses_as_a_robot_does(project):
    scan = project.sim.scan
    assert scan.depth_noise and scan.segmentation == "scene"
    lenient = project.evaluate.lenient
    assert not lenient.scan.depth_noise and lenient.scan.segmentation == "mask"
    assert not lenient.check_parts and lenient.transport_distance_m == 0


def test_summary_separates_lift_part_and_success(mug):
    T = np.eye(4)
    atts = [Attempt("r", f"o{i}", "ours", T, 0.03, T, 0.0, 0, "handle") for i in range(4)]

    def res(lifted: bool, on: bool | None):
        return type(
            "R",
            (),
            {
                "success": lifted and on is not False,
                "lifted": lifted,
                "on_part": on,
                "post_grasp_motion_cm": 0.1,
            },
        )()

    results = [res(True, True), res(True, False), res(False, True), None]
    cell = summarise(atts, results, lenient=[res(True, None)] * 3 + [None])["r"]["ours"]
    assert cell["success_rate"] == 0.25 and cell["lift_rate"] == 0.5 and cell["on_part_rate"] == 0.5
    assert cell["lenient"]["success_rate"] == 0.75 and cell["n"] == 4
