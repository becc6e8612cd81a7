"""A free-floating Panda hand (hand + two prismatic fingers), driven by a fixed constraint.

The URDF reuses pybullet_data's franka_panda collision meshes at panda.urdf's offsets:
fingers on prismatic joints at z=0.0584 of panda_hand, moving along +-y, 0..0.04 m each.
Frame H is panda_hand. The grasp frame G (docs/conventions.md) has H's axes and sits
TCP_OFFSET_M along +z of H: the finger mesh's inner pad face spans z 0.0362..0.0537 of the
finger link, i.e. 0.0946..0.1121 in H, whose centre is 0.1034 (Franka's documented TCP).
"""

from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data

from surfgrasp.sim.poses import inv, to_pb, trans

TCP_OFFSET_M = 0.1034
"""Distance from panda_hand (H) to G along +z of H (centre of the fingertip pads)."""
MAX_OPENING_M = 0.08
"""Largest finger gap of the Panda hand (two fingers, 0.04 m each)."""
FINGER_JOINTS = (0, 1)
"""Joint (= link) indices of the two fingers; finger 0 sits on +y, finger 1 on -y."""
GEAR_ERP = 1.0
"""Error reduction of the finger coupling; softer values let the fingers drift apart."""
GEAR_MAX_FORCE_N = 1000.0
"""Force limit of the finger coupling, well above the closing force."""
T_H_G = trans(0.0, 0.0, TCP_OFFSET_M)

_MESHES = Path(pybullet_data.getDataPath()) / "franka_panda" / "meshes" / "collision"


def _finger_xml(name: str, side: float) -> str:
    rot = "" if side > 0 else ' rpy="0 0 3.14159265359"'
    geom = f'<geometry><mesh filename="{_MESHES / "finger.obj"}"/></geometry>'
    return (
        f'<link name="{name}">'
        '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" '
        'ixy="0" ixz="0" iyz="0"/></inertial>'
        f'<visual><origin xyz="0 0 0"{rot}/>{geom}</visual>'
        f'<collision><origin xyz="0 0 0"{rot}/>{geom}</collision></link>'
        f'<joint name="{name}_joint" type="prismatic"><parent link="hand"/>'
        f'<child link="{name}"/><origin xyz="0 0 0.0584"/><axis xyz="0 {side:g} 0"/>'
        '<limit effort="100" lower="0" upper="0.04" velocity="1"/></joint>'
    )


def hand_urdf() -> str:
    """URDF text of the hand. The base inertial frame is H itself, so PyBullet's base pose
    (which is the inertial frame) equals T_W_H."""
    geom = f'<geometry><mesh filename="{_MESHES / "hand.obj"}"/></geometry>'
    return (
        '<robot name="panda_hand"><link name="hand"><inertial><mass value="0.81"/>'
        '<inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial>'
        f"<visual>{geom}</visual><collision>{geom}</collision></link>"
        f"{_finger_xml('finger_pos_y', 1.0)}{_finger_xml('finger_neg_y', -1.0)}</robot>"
    )


class Hand:
    """The free-floating hand in a Scene; pose targets are grasp frames T_W_G."""

    def __init__(self, scene, T_W_G: np.ndarray, opening_m: float):
        self.scene, self.cid, cfg = scene, scene.cid, scene.cfg
        path = scene.folder / "panda_hand.urdf"
        if not path.exists():
            path.write_text(hand_urdf())
        pos, orn = to_pb(T_W_G @ inv(T_H_G))
        self.body = p.loadURDF(str(path), pos, orn, physicsClientId=self.cid)
        self.constraint = p.createConstraint(
            self.body,
            -1,
            -1,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            pos,
            childFrameOrientation=orn,
            physicsClientId=self.cid,
        )
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, opening_m / 2, physicsClientId=self.cid)
            p.changeDynamics(
                self.body,
                j,
                lateralFriction=cfg.finger_lateral_friction,
                spinningFriction=cfg.finger_spinning_friction,
                physicsClientId=self.cid,
            )
        self._couple_fingers()
        self.T_W_G = np.array(T_W_G, dtype=float)
        self.hold_fingers(opening_m)

    def _couple_fingers(self) -> None:
        """Gear the fingers together like the real hand's mechanism (panda.urdf's mimic
        joint). Two independent force-saturated fingers leave a pinched object neutrally
        stable, and it drifts sideways by millimetres per second."""
        gear = p.createConstraint(
            self.body,
            FINGER_JOINTS[0],
            self.body,
            FINGER_JOINTS[1],
            p.JOINT_GEAR,
            [0, 1, 0],
            [0, 0, 0],
            [0, 0, 0],
            physicsClientId=self.cid,
        )
        p.changeConstraint(
            gear, gearRatio=-1, erp=GEAR_ERP, maxForce=GEAR_MAX_FORCE_N, physicsClientId=self.cid
        )

    def move_linear(self, T_W_G_goal: np.ndarray, speed_mps: float, until=None) -> int:
        """Move the target along a straight line to T_W_G_goal (orientation kept) at
        speed_mps, one step per target update; until(step) -> True stops early.
        Returns the steps taken."""
        start_H, goal_H = self.T_W_G @ inv(T_H_G), T_W_G_goal @ inv(T_H_G)
        _, orn = to_pb(goal_H)  # converted once: the orientation is constant on the line
        dist = np.linalg.norm(goal_H[:3, 3] - start_H[:3, 3])
        n = max(1, int(np.ceil(dist / (speed_mps * self.scene.cfg.time_step_s))))
        force = self.scene.cfg.hand_max_force_n
        for i in range(1, n + 1):
            pos = start_H[:3, 3] + (goal_H[:3, 3] - start_H[:3, 3]) * (i / n)
            p.changeConstraint(self.constraint, pos.tolist(), orn, maxForce=force, physicsClientId=self.cid)
            self.scene.step()
            if until is not None and until(i):
                self.T_W_G = T_W_G_goal.copy()
                self.T_W_G[:3, 3] = pos + T_W_G_goal[:3, :3] @ T_H_G[:3, 3]
                return i
        self.T_W_G = np.array(T_W_G_goal, dtype=float)
        return n

    def follow(self, path: list[np.ndarray]) -> int:
        """Move the target through the grasp poses of ``path`` (T_W_G each), one per step.
        Returns the steps taken."""
        force = self.scene.cfg.hand_max_force_n
        for T_W_G in path:
            pos, orn = to_pb(T_W_G @ inv(T_H_G))
            p.changeConstraint(self.constraint, pos, orn, maxForce=force, physicsClientId=self.cid)
            self.scene.step()
        if path:
            self.T_W_G = np.array(path[-1], dtype=float)
        return len(path)

    def hold_fingers(self, opening_m: float) -> None:
        """Position-control both fingers to a gap of opening_m (metres)."""
        q = min(opening_m, MAX_OPENING_M) / 2
        p.setJointMotorControlArray(
            self.body,
            FINGER_JOINTS,
            p.POSITION_CONTROL,
            targetPositions=[q, q],
            forces=[self.scene.cfg.gripper_force_n] * 2,
            physicsClientId=self.cid,
        )

    def close(self) -> None:
        """Drive both fingers inward at finger_speed_mps with gripper_force_n each; once
        stalled on an object they keep squeezing with that force."""
        v = -self.scene.cfg.finger_speed_mps
        p.setJointMotorControlArray(
            self.body,
            FINGER_JOINTS,
            p.VELOCITY_CONTROL,
            targetVelocities=[v, v],
            forces=[self.scene.cfg.gripper_force_n] * 2,
            physicsClientId=self.cid,
        )

    def finger_state(self) -> tuple[float, float]:
        """(gap between the pads in metres, max finger speed in m/s)."""
        states = p.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.cid)
        return states[0][0] + states[1][0], max(abs(states[0][1]), abs(states[1][1]))

    def set_object_collisions(self, body: int, enabled: bool) -> None:
        """Switch collisions between every hand link and an object body on or off."""
        for link in (-1, *FINGER_JOINTS):
            p.setCollisionFilterPair(self.body, body, link, -1, int(enabled), physicsClientId=self.cid)

    def fingers_near(self, body: int, dist_m: float) -> tuple[bool, bool]:
        """Whether each finger (+y, -y) is within dist_m of the object."""
        return tuple(
            len(p.getClosestPoints(self.body, body, dist_m, linkIndexA=j, physicsClientId=self.cid)) > 0
            for j in FINGER_JOINTS
        )
