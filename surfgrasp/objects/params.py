"""Parameter ranges of the procedural object families (structured-config schemas).

Every range is a ``(low, high)`` pair sampled uniformly; lengths are metres. Only simple
types are used so the dataclasses can serve as Hydra structured-config schemas
(ranges are lists because OmegaConf makes tuple fields read-only).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from surfgrasp.config.ranges import at_least, fraction, nonneg, positive, ranged

Range = list[float]  # [low, high]; lists, not tuples: OmegaConf tuples cannot be overridden


def _range(low: float, high: float):
    """A [low, high] range of positive values (lengths, fractions, exponents)."""
    return ranged(factory=lambda: [low, high], gt=0, pair=True)


def _options(*names: str):
    return field(default_factory=lambda: list(names))


@dataclass
class GraspParams:
    """How expert grasps are placed on the generated geometry."""

    # free space each side of the handle bar's width (the closing axis)
    handle_clearance_m: float = nonneg(0.007)
    rim_clearance_m: float = nonneg(0.012)  # free space each side of a rim wall
    cylinder_clearance_m: float = nonneg(0.007)  # smaller: bodies up to 6.6 cm must fit 8 cm
    max_opening_m: float = positive(0.08)  # Panda maximum finger opening
    rim_depth_m: float = nonneg(0.01)  # rim grasp origin below the rim top
    cylinder_height_frac: float = fraction(0.4)  # side grasp height as a fraction of body height
    # max depth of the origin past the near face: the palm front is 3.75 cm behind G
    side_reach_m: float = nonneg(0.03)


@dataclass
class CollisionParams:
    """Resolution of the primitive-based convex collision parts."""

    wall_sectors: int = at_least(3, 16)  # wedges around a wall; chord error ~2% of the radius
    wall_slabs: int = at_least(1, 4)  # wedges along the wall height (follows curved profiles)
    tube_segments: int = at_least(1, 12)  # convex pieces along a swept handle / band


@dataclass
class MugParams:
    """Mug: hollow revolved body, closed bottom, swept handle toward +x."""

    height_m: Range = _range(0.08, 0.12)
    radius_m: Range = _range(0.035, 0.047)  # outer radius at mid-height
    profiles: list[str] = _options("straight", "tapered", "barrel")
    taper_m: Range = _range(0.003, 0.008)  # top minus bottom outer radius (tapered profile)
    bulge_m: Range = _range(0.003, 0.006)  # extra mid-height radius (barrel profile)
    wall_thickness_m: Range = _range(0.004, 0.007)
    bottom_thickness_m: Range = _range(0.006, 0.010)
    handle_shapes: list[str] = _options("round", "d", "square", "ear")  # objects/mug.py handle_path
    handle_span_m: Range = _range(0.045, 0.068)  # vertical span of the handle centreline
    handle_center_frac: Range = _range(0.45, 0.58)  # handle mid-height / body height
    # wall-to-bar hole: room for two human fingers (the Panda pinches the bar from outside)
    handle_gap_m: Range = _range(0.032, 0.04)
    handle_thickness_m: Range = _range(0.007, 0.012)  # bar thickness along x (closing axis)
    handle_width_m: Range = _range(0.008, 0.016)  # bar width along y
    angular_sections: int = at_least(3, 72)
    handle_path_points: int = at_least(2, 48)


def _cup_params() -> MugParams:
    """Cup: espresso to tea cups, the mug generator with smaller ranges.

    Bodies 5.5-8 cm tall (mugs 8-12 cm), 2.6-3.8 cm in radius (mugs 3.5-4.7 cm), walls
    2.5-4.5 mm (mugs 4-7 mm); handles about half a mug's (span 2.6-4 cm, hole 1.6-2.6 cm,
    bar 5-9 mm thick along the approach and 6-12 mm wide across it). The radial handle
    grasp's fingertips reach 8.8 mm past the bar centre (surfgrasp/sim/gripper.py), so a
    1.6 cm hole keeps them off the wall.
    """
    return MugParams(
        height_m=[0.055, 0.08],
        radius_m=[0.026, 0.038],
        taper_m=[0.002, 0.006],
        bulge_m=[0.002, 0.004],
        wall_thickness_m=[0.0025, 0.0045],
        bottom_thickness_m=[0.004, 0.007],
        handle_span_m=[0.026, 0.04],
        handle_center_frac=[0.45, 0.6],
        handle_gap_m=[0.016, 0.026],
        handle_thickness_m=[0.005, 0.009],
        handle_width_m=[0.006, 0.012],
    )


def _pitcher_params() -> MugParams:
    """Pitcher / jug: the mug generator with larger ranges.

    Bodies 16-24 cm tall and 5-7.2 cm in radius, above the mugs' range; handles about twice
    a mug's (span 9-15 cm, hole 3.5-5.5 cm, bar 1-1.6 cm thick, 1.2-2.2 cm wide: an opening
    of at most 3.6 cm with the clearances, well inside the Panda's 8 cm).
    """
    return MugParams(
        height_m=[0.16, 0.24],
        radius_m=[0.05, 0.072],
        taper_m=[0.004, 0.012],
        bulge_m=[0.004, 0.01],
        wall_thickness_m=[0.004, 0.007],
        bottom_thickness_m=[0.006, 0.01],
        handle_span_m=[0.09, 0.15],
        handle_center_frac=[0.5, 0.62],
        handle_gap_m=[0.035, 0.055],
        handle_thickness_m=[0.01, 0.016],
        handle_width_m=[0.012, 0.022],
    )


@dataclass
class BowlParams:
    """Bowl: hollow revolved body with a rounded wall profile, wide open top."""

    height_m: Range = _range(0.05, 0.09)
    top_radius_m: Range = _range(0.06, 0.10)  # outer radius at the rim
    foot_frac: Range = _range(0.4, 0.6)  # foot radius / top radius
    profile_power: Range = _range(1.6, 2.4)  # r(z) ~ 1-(1-z/h)^p: vertical at the rim
    wall_thickness_m: Range = _range(0.004, 0.007)
    bottom_thickness_m: Range = _range(0.005, 0.009)
    angular_sections: int = at_least(3, 72)


@dataclass
class BottleParams:
    """Bottle: solid loft, round / rounded-square / elliptic body, shoulder and neck."""

    height_m: Range = _range(0.16, 0.30)
    half_width_y_m: Range = _range(0.022, 0.032)  # body half width along the closing axis
    aspect_x: Range = _range(1.15, 1.5)  # x / y half width for non-round sections
    sections: list[str] = _options("round", "rounded_square", "elliptic")
    shoulder_frac: Range = _range(0.55, 0.7)  # shoulder start height / total height
    neck_frac: Range = _range(0.12, 0.2)  # neck length / total height
    neck_radius_m: Range = _range(0.011, 0.016)
    ring_points: int = at_least(3, 64)


@dataclass
class CanParams:
    """Can: solid cylinder with a bevelled bottom and a raised top rim."""

    height_m: Range = _range(0.09, 0.16)
    radius_m: Range = _range(0.026, 0.033)  # up to a 6.6 cm soda can
    rim_height_m: Range = _range(0.002, 0.004)
    angular_sections: int = at_least(3, 64)


@dataclass
class BoxParams:
    """Box: cuboid; thin along y so the side grasp closes across it."""

    size_x_m: Range = _range(0.06, 0.20)
    size_y_m: Range = _range(0.03, 0.064)  # closing axis: <= 8 cm minus 2 clearances
    height_m: Range = _range(0.08, 0.25)


@dataclass
class BagParams:
    """Bag / tote: trapezoid prism body with an arched strap in the xz plane."""

    height_m: Range = _range(0.18, 0.30)  # body height (handle excluded)
    top_width_m: Range = _range(0.20, 0.34)  # along x
    bottom_width_ratio: Range = _range(0.8, 1.05)  # bottom / top width
    depth_m: Range = _range(0.08, 0.15)  # along y
    handle_span_frac: Range = _range(0.35, 0.6)  # strap foot distance / top width
    handle_rise_m: Range = _range(0.06, 0.11)  # strap top above the body top
    handle_thickness_m: Range = _range(0.008, 0.014)  # along the closing axis (z at the top)
    handle_width_m: Range = _range(0.016, 0.03)  # along y
    handle_path_points: int = at_least(2, 48)


@dataclass
class HeadphonesParams:
    """Headphones lying flat: two hollow ear cups (open side up) and a flat headband arc."""

    cup_radius_m: Range = _range(0.03, 0.045)
    cup_height_m: Range = _range(0.03, 0.045)
    cup_wall_m: Range = _range(0.004, 0.007)
    cup_bottom_m: Range = _range(0.004, 0.007)
    cup_distance_m: Range = _range(0.13, 0.18)  # between cup centres along x
    band_reach_m: Range = _range(0.08, 0.12)  # headband arc apex along +y
    band_thickness_m: Range = _range(0.008, 0.013)  # in the horizontal plane
    band_height_m: Range = _range(0.014, 0.024)  # vertical; band rests on the table
    angular_sections: int = at_least(3, 64)
    band_path_points: int = at_least(2, 64)


@dataclass
class PrimCylinderParams:
    """Primitive cylinder for the cylinder surface model.

    The paper's 10-80 'cm' diameters cannot fit a Panda (8 cm max; docs/method.md#training): read as mm
    and capped so diameter + 2 clearances <= 8 cm; heights are metric 8-25 cm.
    """

    radius_m: Range = _range(0.01, 0.033)
    height_m: Range = _range(0.08, 0.25)
    angular_sections: int = at_least(3, 64)


@dataclass
class PrimCuboidParams:
    """Primitive cuboid for the cylinder surface model (sizes: see PrimCylinderParams)."""

    size_x_m: Range = _range(0.02, 0.066)
    size_y_m: Range = _range(0.02, 0.066)
    height_m: Range = _range(0.08, 0.25)


@dataclass
class FamilyParams:
    """All family schemas plus the shared grasp and collision settings."""

    mug: MugParams = field(default_factory=MugParams)
    bowl: BowlParams = field(default_factory=BowlParams)
    bottle: BottleParams = field(default_factory=BottleParams)
    can: CanParams = field(default_factory=CanParams)
    box: BoxParams = field(default_factory=BoxParams)
    bag: BagParams = field(default_factory=BagParams)
    headphones: HeadphonesParams = field(default_factory=HeadphonesParams)
    prim_cylinder: PrimCylinderParams = field(default_factory=PrimCylinderParams)
    prim_cuboid: PrimCuboidParams = field(default_factory=PrimCuboidParams)
    # the mug generator at about half and twice a mug's size
    cup: MugParams = field(default_factory=_cup_params)
    pitcher: MugParams = field(default_factory=_pitcher_params)
    grasp: GraspParams = field(default_factory=GraspParams)
    collision: CollisionParams = field(default_factory=CollisionParams)


def sample(rng, value_range) -> float:
    """One uniform sample from a ``(low, high)`` range (tuple or OmegaConf list)."""
    low, high = value_range
    return float(rng.uniform(low, high))


def choose(rng, options) -> str:
    """One option of a non-empty sequence of strings."""
    options = list(options)
    return str(options[int(rng.integers(len(options)))])
