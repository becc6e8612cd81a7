"""Lift-trial throughput on one core: N box side-grasp trials, serial, fresh client each.

Usage: python benchmarks/lift.py [N]. The last line printed is a JSON object of the figures.
"""

import json
import sys
import time

from surfgrasp.sim import SimConfig, run_lift_trial
from surfgrasp.sim.poses import grasp_frame
from surfgrasp.sim.primitives import box_object

TARGET_S_PER_TRIAL = 0.5


def main(n: int = 20) -> dict:
    box = box_object((0.06, 0.08, 0.10))
    T_O_G = grasp_frame(approach=(0, -1, 0), closing=(1, 0, 0), origin=(0, 0.02, 0.06))
    cfg = SimConfig()
    run_lift_trial(box, 0.07, T_O_G=T_O_G, sim_cfg=cfg)  # warm-up: imports, mesh cache
    start = time.perf_counter()
    successes = sum(run_lift_trial(box, 0.07, T_O_G=T_O_G, yaw_rad=0.1 * i, sim_cfg=cfg).success
                    for i in range(n))
    s_per_trial = (time.perf_counter() - start) / n
    figures = {"trials": n, "successes": successes, "trials_per_s": 1.0 / s_per_trial,
               "s_per_trial": s_per_trial, "target_s_per_trial": TARGET_S_PER_TRIAL,
               "ratio_to_target": s_per_trial / TARGET_S_PER_TRIAL}
    print(f"{figures['trials_per_s']:.2f} trials/s, {s_per_trial:.3f} s/trial "
          f"({successes}/{n} lifted)")
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
