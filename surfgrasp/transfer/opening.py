"""Gripper opening: each method's own, or read off the observed cloud.

A transferred grasp carries an opening: the anchor's, scaled by the method's size
estimate (ours: the fitted scale; NOCS: the unit-cube scale; naive: none). That holds for
pinches of thin parts whose width the demonstration fixes (a handle bar, a rim wall). A
cylinder model's scale does not follow a body's width (a 2.6 cm anchor cylinder and an
8 cm bottle), so for the surfaces in ``OpeningConfig.surfaces`` the opening is read off
the cloud instead, the same way for every method: the points the fingers would sweep on
the approach (within a finger's width of the closing plane, from a finger length before
the pads to the pads' far edge, and within the hand's maximum span) must fit between the
pads with a clearance on each side. Points outside that slab (an opposite cup wall, the
rest of the object) do not constrain the opening.

NOCS has a rule of its own (``OpeningConfig.nocs_surfaces``): its grasp is the
representative's, carried by a pose that is off by the yaw error, so the bar it should
close on is displaced along the closing direction; a pinch as narrow as the
representative's own misses a handle displaced by 2 cm, where an opening read off the
cloud still spans it. Stage `tune` chooses each rule on the method's own val trials.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from surfgrasp.geometry.transforms import invert_T, transform_points
from surfgrasp.transfer.config import OpeningConfig
from surfgrasp.transfer.result import GraspResult


def cloud_opening(
    cloud_W: np.ndarray, T_W_G: np.ndarray, cfg: OpeningConfig, max_opening_m: float
) -> float | None:
    """Opening [m] (at most ``max_opening_m``) that clears the cloud's material between the
    fingers; None when the slab between the fingers holds no point (closing on air)."""
    T_G_W = invert_T(T_W_G)
    p = transform_points(T_G_W, cloud_W)
    half_span = max_opening_m / 2
    slab = (
        (np.abs(p[:, 0]) <= cfg.finger_half_width_m)
        & (p[:, 2] >= -cfg.finger_reach_m)
        & (p[:, 2] <= cfg.pad_half_length_m)
        & (np.abs(p[:, 1]) <= half_span)
    )
    if not slab.any():
        return None
    width = 2.0 * float(np.abs(p[slab, 1]).max()) + 2.0 * cfg.clearance_m
    return float(np.clip(width, cfg.min_opening_m, max_opening_m))


def cloud_surfaces(cfg: OpeningConfig, method: str) -> list[str]:
    """The surfaces on which ``method``'s grasps open by the cloud: NOCS has a rule of its
    own (``nocs_surfaces``), every other method follows ``surfaces``."""
    return cfg.nocs_surfaces if method.startswith("nocs") else cfg.surfaces


def with_cloud_opening(
    result: GraspResult, cloud_W: np.ndarray, cfg: OpeningConfig, max_opening_m: float
) -> GraspResult:
    """The result with its opening read off the cloud where its surface is one of its
    method's cloud surfaces (:func:`cloud_surfaces`; unchanged otherwise, or when the slab
    holds no point)."""
    if result.surface not in cloud_surfaces(cfg, result.method):
        return result
    opening = cloud_opening(cloud_W, result.T_world_grasp, cfg, max_opening_m)
    return result if opening is None else replace(result, opening_m=opening)
