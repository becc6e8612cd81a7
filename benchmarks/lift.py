"""Lift-trial throughput on one core: N box side-grasp trials and N generated-mug handle
trials, serial, fresh client each.

Usage: python benchmarks/lift.py [N]. The last line printed is a JSON object of the figures
(box figures at the top level as before, the generated mug's under "mug").
"""

import json
import sys
import time

from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.lift import run_lift_trial
from surfgrasp.sim.poses import grasp_frame
from surfgrasp.sim.primitives import box_object

TARGET_S_PER_TRIAL = 0.5


def _time_trials(obj, opening_m, T_O_G, n: int, cfg: SimConfig) -> tuple[float, int]:
    run_lift_trial(obj, opening_m, T_O_G=T_O_G, sim_cfg=cfg)  # warm-up: imports, mesh cache
    start = time.perf_counter()
    successes = sum(
        run_lift_trial(obj, opening_m, T_O_G=T_O_G, yaw_rad=0.1 * i, sim_cfg=cfg).success for i in range(n)
    )
    return (time.perf_counter() - start) / n, successes


def main(n: int = 20) -> dict:
    cfg = SimConfig()
    box = box_object((0.06, 0.08, 0.10))
    T_O_G = grasp_frame(approach=(0, -1, 0), closing=(1, 0, 0), origin=(0, 0.02, 0.06))
    s_per_trial, successes = _time_trials(box, 0.07, T_O_G, n, cfg)
    figures = {
        "trials": n,
        "successes": successes,
        "trials_per_s": 1.0 / s_per_trial,
        "s_per_trial": s_per_trial,
        "target_s_per_trial": TARGET_S_PER_TRIAL,
        "ratio_to_target": s_per_trial / TARGET_S_PER_TRIAL,
    }
    print(f"box: {figures['trials_per_s']:.2f} trials/s, {s_per_trial:.3f} s/trial ({successes}/{n} lifted)")
    try:
        from surfgrasp.objects.registry import generate_object
    except ImportError:  # objects package absent: box figures only
        generate_object = None
    if generate_object is not None:
        mug = generate_object("mug", 0)  # 77 convex parts: the typical generated object
        g = mug.grasps["handle"]
        m_s, m_ok = _time_trials(mug, g.opening_m, g.T_obj_grasp, n, cfg)
        figures["mug"] = {
            "trials": n,
            "successes": m_ok,
            "trials_per_s": 1.0 / m_s,
            "s_per_trial": m_s,
            "collision_parts": len(mug.collision_parts),
            "ratio_to_target": m_s / TARGET_S_PER_TRIAL,
        }
        print(f"generated mug (handle): {1.0 / m_s:.2f} trials/s, {m_s:.3f} s/trial ({m_ok}/{n} lifted)")
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
