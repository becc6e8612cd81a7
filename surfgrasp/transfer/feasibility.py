"""Is a grasp executable on the observed cloud? Two checks in the grasp frame G.

G (docs/conventions.md): the fingers close along y, the hand approaches along +z, the pads
are centred on the origin. The Panda hand's collision meshes (pybullet_data's franka_panda,
as stage `scan` and the lift trials use them) give the boxes below, measured in G:

- each finger: 2.1 cm wide along x, 2.64 cm thick along y outward from its pad face at
  +-opening/2, from z = -4.5 cm (where it meets the hand) to its tip at z = +0.9 cm;
- the hand body: 6.3 cm along x, 20.4 cm along y, z from -12.9 to -3.7 cm.

1. **Material between the pads.** At least ``min_pad_points`` cloud points lie between the
   open pads (|x| within a pad's half width, |z| within its half length, |y| < opening / 2);
   otherwise the fingers close on air.
2. **A clear approach.** The hand moves in a straight line from the pre-grasp (the grasp
   moved back by the pre-grasp offset along -z) to the grasp, with the fingers open. The
   volume the fingers and the hand sweep is each box extended by that offset along -z; at
   most ``max_contact_points`` cloud points may lie in it (scan noise), after each box is
   shrunk by ``margin_m`` on every side (the meshes are rounder than their boxes).

A grasp that fails either check would not lift its object however low its fit error is.
Used by ``--surface auto`` (transfer/auto.py) to drop surfaces whose best grasp is not
executable, by ``transfer.select: feasible`` (transfer/ours.py) to pass over candidates whose
grasp is not, and reported with every CLI grasp. Thresholds: ``transfer.feasibility``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from surfgrasp.geometry.transforms import invert_T, transform_points
from surfgrasp.transfer.config import FeasibilityConfig

# Panda hand in G, metres (pybullet_data franka_panda/meshes/collision, TCP 0.1034 m).
FINGER_HALF_WIDTH_M = 0.0105
FINGER_THICKNESS_M = 0.0264
FINGER_Z_M = (-0.0450, 0.0088)
PAD_HALF_LENGTH_M = 0.0088
HAND_HALF_X_M = 0.0316
HAND_HALF_Y_M = 0.1040
HAND_Z_M = (-0.1293, -0.0374)


@dataclass(frozen=True)
class Feasibility:
    """The two checks' counts and their verdict."""

    pad_points: int  # cloud points between the open pads
    contact_points: int  # cloud points in the swept volume of the open hand
    feasible: bool

    def to_json(self) -> dict:
        return {
            "pad_points": int(self.pad_points),
            "contact_points": int(self.contact_points),
            "feasible": bool(self.feasible),
        }


def _in_box(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.all((p >= lo) & (p <= hi), axis=1)


def swept_boxes(opening_m: float, approach_m: float, margin_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(low, high) corners in G of the boxes the open hand sweeps from the pre-grasp."""
    half = opening_m / 2.0
    fz0, fz1 = FINGER_Z_M[0] - approach_m, FINGER_Z_M[1]
    hz0, hz1 = HAND_Z_M[0] - approach_m, HAND_Z_M[1]
    boxes = [
        ((-FINGER_HALF_WIDTH_M, half, fz0), (FINGER_HALF_WIDTH_M, half + FINGER_THICKNESS_M, fz1)),
        ((-FINGER_HALF_WIDTH_M, -half - FINGER_THICKNESS_M, fz0), (FINGER_HALF_WIDTH_M, -half, fz1)),
        ((-HAND_HALF_X_M, -HAND_HALF_Y_M, hz0), (HAND_HALF_X_M, HAND_HALF_Y_M, hz1)),
    ]
    m = np.full(3, margin_m)
    return [(np.asarray(lo) + m, np.asarray(hi) - m) for lo, hi in boxes]


def grasp_feasibility(
    cloud_W: np.ndarray,
    T_W_G: np.ndarray,
    opening_m: float,
    approach_m: float,
    cfg: FeasibilityConfig,
) -> Feasibility:
    """The checks of the module docstring for a grasp T_W_G opened to ``opening_m`` and
    approached over ``approach_m`` (the pre-grasp offset), on a cloud (N, 3) in W."""
    p = transform_points(invert_T(np.asarray(T_W_G, dtype=np.float64)), np.asarray(cloud_W, np.float64))
    between = (
        (np.abs(p[:, 0]) <= FINGER_HALF_WIDTH_M)
        & (np.abs(p[:, 2]) <= PAD_HALF_LENGTH_M)
        & (np.abs(p[:, 1]) < opening_m / 2.0)
    )
    hit = np.zeros(len(p), dtype=bool)
    for lo, hi in swept_boxes(opening_m, approach_m, cfg.margin_m):
        hit |= _in_box(p, lo, hi)
    pads, contacts = int(between.sum()), int(hit.sum())
    return Feasibility(pads, contacts, pads >= cfg.min_pad_points and contacts <= cfg.max_contact_points)
