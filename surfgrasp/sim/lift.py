"""Lift test of one grasp: place, approach, close, lift, hold, judge (docs/method.md#evaluation).

Each trial builds a fresh DIRECT client, uses a fixed time step and no wall clock, so the
same inputs give bit-identical results in any process.
"""

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.gripper import MAX_OPENING_M, Hand
from surfgrasp.sim.poses import trans
from surfgrasp.sim.scene import Scene


@dataclass
class LiftResult:
    """Outcome of one lift trial. Poses are row-major nested lists of 4x4 matrices in W."""

    success: bool
    post_grasp_motion_cm: float
    """Object translation between the settled pose and the pose after closing."""
    post_grasp_rotation_deg: float
    """Object rotation angle over the same interval."""
    lifted_height_m: float
    """Rise of the object origin between the settled pose and the end of the hold."""
    finger_gap_m: float
    """Gap between the finger pads at the end of the trial."""
    fingers_near: tuple[bool, bool]
    """Whether the +y / -y finger is within success_contact_dist_m of the object at the end."""
    failure: str
    """'' on success, else the first reason: closed_on_air, dropped, not_lifted, lost_contact."""
    sim_steps: int
    T_W_O_settled: list = field(default_factory=list)
    T_W_G: list = field(default_factory=list)
    trajectory: list = field(default_factory=list)
    """With record_every > 0: [time_s, T_W_O, T_W_hand] rows (4x4 nested lists) over the trial."""


def _phase_close(scene: Scene, hand: Hand) -> int:
    """Close until the fingers stall or close_max_s passes; returns the steps taken."""
    cfg = scene.cfg
    hand.close()
    n = int(cfg.close_max_s / cfg.time_step_s)
    window = 10
    gaps = []
    for i in range(n):
        scene.step()
        gaps.append(hand.finger_state()[0])
        # Stalled: the gap changed by < 5 % of the free closing travel over the window
        # (fingers on an object), or the fingers are fully closed (on air).
        travel = 2 * cfg.finger_speed_mps * cfg.time_step_s * window
        if gaps[-1] < cfg.closed_gap_m or (i >= window and abs(gaps[-1 - window] - gaps[-1]) < 0.05 * travel):
            return i + 1
    return n


def _lift_until_lost(scene: Scene, hand: Hand, body: int) -> int:
    """Lift by lift_height_m then hold hold_s; stops early once the object has left both
    fingers (its fate is decided). Returns the steps taken."""
    cfg = scene.cfg

    def lost(i: int) -> bool:
        return i % 10 == 0 and not any(hand.fingers_near(body, 0.02))

    T_top = trans(0, 0, cfg.lift_height_m) @ hand.T_W_G
    steps = hand.move_linear(T_top, cfg.approach_speed_mps, until=lost)
    if lost(0):
        return steps
    for i in range(int(cfg.hold_s / cfg.time_step_s)):
        scene.step()
        if lost(i + 1):
            return steps + i + 1
    return steps + int(cfg.hold_s / cfg.time_step_s)


def _judge(scene: Scene, hand: Hand, body: int, T_settled: np.ndarray) -> tuple[bool, str]:
    cfg = scene.cfg
    dz = scene.pose(body)[2, 3] - T_settled[2, 3]
    near = hand.fingers_near(body, cfg.success_contact_dist_m)
    if dz < cfg.success_lift_fraction * cfg.lift_height_m:
        return False, "dropped" if dz < 0.5 * cfg.lift_height_m * cfg.success_lift_fraction else "not_lifted"
    if not all(near):
        return False, "lost_contact"
    return True, ""


def _motion(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(translation in cm, rotation in deg) between two poses of the object."""
    dt = np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]) * 100.0
    dR = Rotation.from_matrix(T_a[:3, :3].T @ T_b[:3, :3]).magnitude()
    return float(dt), float(np.degrees(dR))


def _grasp(
    scene: Scene,
    body: int,
    T_W_G: np.ndarray,
    opening_m: float,
    record_every: int = 0,
    trajectory: list | None = None,
) -> tuple[Hand, int]:
    """Pre-grasp, approach along +z of G, close. Returns the hand and the steps taken."""
    cfg = scene.cfg
    hand = Hand(
        scene,
        T_W_G @ trans(0, 0, -cfg.pregrasp_offset_m),
        min(opening_m + cfg.finger_open_margin_m, MAX_OPENING_M),
    )
    if record_every > 0 and trajectory is not None:
        scene.on_step = _recorder(scene, body, hand, record_every, trajectory)
    if not cfg.approach_collisions:
        hand.set_object_collisions(body, False)
    steps = hand.move_linear(T_W_G, cfg.approach_speed_mps)
    hand.set_object_collisions(body, True)
    return hand, steps + _phase_close(scene, hand)


def run_lift_trial(
    obj,
    opening_m: float,
    T_O_G: np.ndarray | None = None,
    T_W_G: np.ndarray | None = None,
    yaw_rad: float = 0.0,
    sim_cfg: SimConfig | None = None,
    seed: int = 0,
    record_every: int = 0,
) -> LiftResult:
    """Lift-test one grasp of an object (SimObject, objects.ObjectModel or (mesh, parts)).

    The grasp is T_O_G (object frame, applied to the settled pose) or T_W_G (world frame);
    opening_m is the finger gap (metres) to open to before the approach, clearance
    included. The object is placed upright at yaw_rad
    about +z; seed drives only the placement jitter (SimConfig.placement_jitter_m).
    With ``record_every`` > 0 the object and hand poses are recorded every that many steps.
    """
    cfg = sim_cfg or SimConfig()
    if (T_O_G is None) == (T_W_G is None):
        raise ValueError("give exactly one of T_O_G and T_W_G")
    with Scene(cfg) as scene:
        body = scene.place_upright(obj, yaw_rad, np.random.default_rng(seed))
        T_settled = scene.pose(body)
        T_W_G = T_settled @ T_O_G if T_W_G is None else np.asarray(T_W_G, dtype=float)
        return lift_body(scene, body, T_W_G, opening_m, record_every)


def lift_body(
    scene: Scene, body: int, T_W_G: np.ndarray, opening_m: float, record_every: int = 0
) -> LiftResult:
    """Grasp, lift and judge one settled body of a scene (other bodies may stand around it)."""
    cfg = scene.cfg
    T_settled = scene.pose(body)
    T_W_G = np.asarray(T_W_G, dtype=float)
    trajectory: list = []
    hand, steps = _grasp(scene, body, T_W_G, opening_m, record_every, trajectory)
    scene.step(int(cfg.squeeze_s / cfg.time_step_s))
    motion_cm, motion_deg = _motion(T_settled, scene.pose(body))
    gap, _ = hand.finger_state()
    if gap < cfg.closed_gap_m:
        success, failure = False, "closed_on_air"
    else:
        steps += _lift_until_lost(scene, hand, body)
        success, failure = _judge(scene, hand, body, T_settled)
    return LiftResult(
        success=success,
        post_grasp_motion_cm=motion_cm,
        post_grasp_rotation_deg=motion_deg,
        lifted_height_m=float(scene.pose(body)[2, 3] - T_settled[2, 3]),
        finger_gap_m=float(hand.finger_state()[0]),
        fingers_near=hand.fingers_near(body, cfg.success_contact_dist_m),
        failure=failure,
        sim_steps=int(steps + int(cfg.squeeze_s / cfg.time_step_s)),
        T_W_O_settled=T_settled.tolist(),
        T_W_G=T_W_G.tolist(),
        trajectory=trajectory,
    )


def _recorder(scene: Scene, body: int, hand: Hand, every: int, out: list):
    """A Scene.on_step hook appending [time_s, T_W_O, T_W_hand] every ``every`` steps."""

    def record(step: int) -> None:
        if step % every == 0:
            t = step * scene.cfg.time_step_s
            out.append([t, scene.pose(body).tolist(), scene.pose(hand.body).tolist()])

    return record
