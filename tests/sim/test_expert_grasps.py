"""Every family's expert grasps lift their objects in the lift simulation (paper Table 3
needs >= 90 % success per row and post-grasp motion < 0.7 cm; docs/method.md#evaluation)."""

import numpy as np
import pytest

from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.parallel import TrialSpec, run_trials

objects = pytest.importorskip("surfgrasp.objects.registry")

pytestmark = pytest.mark.sim

MIN_SUCCESS = 0.9
MAX_MEAN_MOTION_CM = 0.7
SLOW_SEEDS = range(10)


def _pairs():
    """(family, surface) of every expert grasp, from each family's seed-0 object."""
    return [(f, s) for f in objects.FAMILIES for s in sorted(objects.generate_object(f, 0).grasps)]


PAIRS = _pairs()


def _trials(family, surface, seeds, yaw_step):
    trials = []
    for seed in seeds:
        o = objects.generate_object(family, seed)
        g = o.grasps[surface]
        trials.append(
            TrialSpec(
                o, g.opening_m, T_O_G=g.T_obj_grasp, yaw_rad=yaw_step * seed, seed=seed, sim_cfg=SimConfig()
            )
        )
    return trials


def _summary(results):
    return [(r.success, r.failure, round(r.post_grasp_motion_cm, 2)) for r in results]


@pytest.mark.parametrize("family,surface", PAIRS, ids=[f"{f}-{s}" for f, s in PAIRS])
def test_expert_grasp_lifts_one_seed(family, surface):
    (r,) = run_trials(_trials(family, surface, [1], 0.3))
    assert r.success, (family, surface, r.failure, r)
    assert r.post_grasp_motion_cm < 1.0, r


@pytest.mark.slow
@pytest.mark.parametrize("family,surface", PAIRS, ids=[f"{f}-{s}" for f, s in PAIRS])
def test_expert_grasps_succeed_across_seeds_and_yaws(family, surface):
    trials = _trials(family, surface, SLOW_SEEDS, 0.7)
    results = run_trials(trials, processes=2)
    rate = np.mean([r.success for r in results])
    motion = np.mean([r.post_grasp_motion_cm for r in results])
    assert rate >= MIN_SUCCESS, _summary(results)
    assert motion < MAX_MEAN_MOTION_CM, _summary(results)
