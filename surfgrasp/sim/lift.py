"""Lift test of one grasp: place, approach, close, lift, hold, judge (docs/method.md#evaluation).

Each trial builds a fresh DIRECT client, uses a fixed time step and no wall clock, so the
same inputs give bit-identical results in any process.
"""

from dataclasses import dataclass, field

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.gripper import MAX_OPENING_M, T_H_G, Hand
from surfgrasp.sim.poses import inv, trans
from surfgrasp.sim.scene import Scene, draw_dynamics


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
    """'' on success, else the first reason: closed_on_air, dropped, not_lifted,
    lost_contact, then over the transport: dropped_in_transport, slipped, swung; off_part
    when the object was held but the grasp is not on the row's part (eval/parts.py)."""
    sim_steps: int
    mass_kg: float = 0.0
    """The object's mass in this trial (SimConfig.materials)."""
    lateral_friction: float = 0.0
    """The object's friction coefficient in this trial (SimConfig.object_friction)."""
    transport_slip_cm: float | None = None
    """The object's displacement relative to the hand over the transport (None: none run)."""
    transport_swing_deg: float | None = None
    """The object's rotation relative to the hand over the transport."""
    lifted: bool = False
    """Lifted, held and carried: success before the part check."""
    on_part: bool | None = None
    """Whether the grasp is on the part its row asks for (None: not checked)."""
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


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """The minimum-jerk position profile 10 s^3 - 15 s^4 + 6 s^5 at phase s in [0, 1]."""
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def _transport(
    scene: Scene, hand: Hand, body: int, T_H_O_closed: np.ndarray
) -> tuple[int, float, float, str]:
    """Carry the held object ``transport_distance_m`` along +x of W on a minimum-jerk
    profile, stop and wait ``transport_settle_s``. Returns the steps, the object's slip (cm:
    how far its point that sat at the grasp centre moved in the hand) and swing (deg: its
    rotation in the hand) since the fingers closed (``T_H_O_closed``: over the lift and the
    carry), and the failure ('' if it stayed held)."""
    cfg = scene.cfg
    n = max(1, round(cfg.transport_time_s / cfg.time_step_s))
    start = hand.T_W_G.copy()
    path = []
    for x in cfg.transport_distance_m * minimum_jerk(np.arange(1, n + 1) / n):
        T = start.copy()
        T[0, 3] += x
        path.append(T)
    steps = hand.follow(path)
    settle = int(cfg.transport_settle_s / cfg.time_step_s)
    scene.step(settle)
    T_H_O = inv(scene.pose(hand.body)) @ scene.pose(body)
    # slip: how far the object's point that was at the grasp centre has moved in the hand
    p_H = T_H_G[:3, 3]
    p_O = inv(T_H_O_closed)[:3, :3] @ p_H + inv(T_H_O_closed)[:3, 3]
    slip_cm = float(np.linalg.norm(T_H_O[:3, :3] @ p_O + T_H_O[:3, 3] - p_H)) * 100.0
    swing_deg = _motion(T_H_O_closed, T_H_O)[1]
    if not all(hand.fingers_near(body, cfg.success_contact_dist_m)):
        failure = "dropped_in_transport"
    elif slip_cm > 100.0 * cfg.max_slip_m:
        failure = "slipped"
    elif swing_deg > cfg.max_swing_deg:
        failure = "swung"
    else:
        failure = ""
    return steps + settle, slip_cm, swing_deg, failure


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
    included. The object is placed upright at yaw_rad about +z; seed drives the placement
    jitter (SimConfig.placement_jitter_m) and, on a stream of its own, the trial's mass and
    friction (:func:`surfgrasp.sim.scene.draw_dynamics`).
    With ``record_every`` > 0 the object and hand poses are recorded every that many steps.
    """
    cfg = sim_cfg or SimConfig()
    if (T_O_G is None) == (T_W_G is None):
        raise ValueError("give exactly one of T_O_G and T_W_G")
    dynamics = draw_dynamics(cfg, obj, np.random.default_rng([seed, DYNAMICS_STREAM]))
    with Scene(cfg) as scene:
        body = scene.place_upright(obj, yaw_rad, np.random.default_rng(seed), dynamics)
        T_settled = scene.pose(body)
        T_W_G = T_settled @ T_O_G if T_W_G is None else np.asarray(T_W_G, dtype=float)
        return lift_body(scene, body, T_W_G, opening_m, record_every)


DYNAMICS_STREAM = 1
"""The seed stream of a trial's mass and friction, apart from its placement jitter's."""


def lift_body(
    scene: Scene, body: int, T_W_G: np.ndarray, opening_m: float, record_every: int = 0
) -> LiftResult:
    """Grasp, lift, carry and judge one settled body of a scene (other bodies may stand
    around it); the body's mass and friction are recorded in the result."""
    cfg = scene.cfg
    T_settled = scene.pose(body)
    T_W_G = np.asarray(T_W_G, dtype=float)
    trajectory: list = []
    hand, steps = _grasp(scene, body, T_W_G, opening_m, record_every, trajectory)
    scene.step(int(cfg.squeeze_s / cfg.time_step_s))
    motion_cm, motion_deg = _motion(T_settled, scene.pose(body))
    T_H_O_closed = inv(scene.pose(hand.body)) @ scene.pose(body)
    gap, _ = hand.finger_state()
    slip_cm = swing_deg = None
    info = p.getDynamicsInfo(body, -1, physicsClientId=scene.cid)  # (mass, lateral friction, ...)
    if gap < cfg.closed_gap_m:
        success, failure = False, "closed_on_air"
    else:
        steps += _lift_until_lost(scene, hand, body)
        success, failure = _judge(scene, hand, body, T_settled)
        if success and cfg.transport_distance_m > 0:
            n, slip_cm, swing_deg, failure = _transport(scene, hand, body, T_H_O_closed)
            steps += n
            success = not failure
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
        mass_kg=float(info[0]),
        lateral_friction=float(info[1]),
        transport_slip_cm=slip_cm,
        transport_swing_deg=swing_deg,
        lifted=success,
    )


def _recorder(scene: Scene, body: int, hand: Hand, every: int, out: list):
    """A Scene.on_step hook appending [time_s, T_W_O, T_W_hand] every ``every`` steps."""

    def record(step: int) -> None:
        if step % every == 0:
            t = step * scene.cfg.time_step_s
            out.append([t, scene.pose(body).tolist(), scene.pose(hand.body).tolist()])

    return record
