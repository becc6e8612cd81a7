"""PyBullet simulation: scene, scanning camera, free-floating Panda hand, lift test.

The camera (open3d) is imported lazily by `from surfgrasp.sim.camera import ...`, so lift
workers do not pay for it.
"""

from surfgrasp.sim.config import ScanConfig, SimConfig
from surfgrasp.sim.gripper import MAX_OPENING_M, TCP_OFFSET_M, Hand
from surfgrasp.sim.lift import LiftResult, run_lift_trial
from surfgrasp.sim.parallel import TrialSpec, run_trial, run_trials
from surfgrasp.sim.scene import Scene, SimObject, as_sim_object

__all__ = [
    "Hand", "LiftResult", "MAX_OPENING_M", "ScanConfig", "Scene", "SimConfig", "SimObject",
    "TCP_OFFSET_M", "TrialSpec", "as_sim_object", "run_lift_trial", "run_trial", "run_trials",
]
