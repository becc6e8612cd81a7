"""Bowl family: hollow revolved body, wide open top, wall vertical at the rim."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grasps import rim_grasp
from .meshing import hollow_shell
from .mug import body_solids, cup_parts
from .params import BowlParams, CollisionParams, GraspParams, sample
from .spec import FamilyBuild


@dataclass(frozen=True)
class BowlBody:
    """Outer radius r(z) = foot + (top - foot) (1 - (1 - z/h)^power), metres."""

    height: float
    top_radius: float
    foot_radius: float
    power: float
    wall: float
    bottom: float

    def r(self, z):
        """Outer radius (m) at height z (m); dr/dz = 0 at the rim."""
        s = 1.0 - np.clip(np.asarray(z, dtype=np.float64) / self.height, 0.0, 1.0)
        return self.foot_radius + (self.top_radius - self.foot_radius) * (1.0 - s**self.power)


def make_bowl(rng, p: BowlParams, gp: GraspParams, cp: CollisionParams) -> FamilyBuild:
    """A watertight bowl in O with a 'rim' grasp on the -x side."""
    top = sample(rng, p.top_radius_m)
    b = BowlBody(
        sample(rng, p.height_m),
        top,
        top * sample(rng, p.foot_frac),
        sample(rng, p.profile_power),
        sample(rng, p.wall_thickness_m),
        sample(rng, p.bottom_thickness_m),
    )
    outer, cavity = body_solids(b, p.angular_sections)
    mesh = hollow_shell(outer, cavity)
    rim_z = b.height - gp.rim_depth_m
    grasps = {"rim": rim_grasp(-(float(b.r(rim_z)) - 0.5 * b.wall), rim_z, b.wall, gp)}
    size = {
        "height_m": b.height,
        "top_radius_m": b.top_radius,
        "foot_radius_m": b.foot_radius,
        "wall_thickness_m": b.wall,
        "bottom_thickness_m": b.bottom,
    }
    return FamilyBuild(mesh, cup_parts(b, cp), grasps, size)
