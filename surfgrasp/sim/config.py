"""Typed configuration schemas of the simulation (usable as Hydra structured configs).

All lengths are metres, times seconds, angles radians, forces newtons, masses kilograms.
"""

from dataclasses import dataclass

from surfgrasp.config.ranges import at_least, finite, fraction, nonneg, positive, ranged


@dataclass
class SimConfig:
    """Physics, scene and lift-test settings of one PyBullet trial."""

    table_height_m: float = finite(0.0)
    """z of the table top in W (conventions.md: the table top is z = table_height_m)."""
    table_half_extent_m: float = positive(0.5)
    """Half side of the square table box; wide enough for any object and the hand."""
    table_thickness_m: float = positive(0.05)
    """Thickness of the static table box below its top."""
    time_step_s: float = positive(1.0 / 240.0)
    """Physics step; PyBullet's default, coarse but stable with the solver settings below."""
    solver_iterations: int = at_least(1, 30)
    """Constraint-solver iterations per step; fewer than the default 50 for speed."""
    gravity_mps2: float = nonneg(9.81)
    """Magnitude of gravity along -z of W."""
    object_mass_kg: float = positive(0.25)
    """Object mass. NDF uses 0.01 kg, which makes any pinch hold; a real mug is ~0.3 kg,
    so a realistic 0.25 kg keeps bad grasps (slipping, tipping) failing."""
    object_lateral_friction: float = nonneg(0.5)
    """Object Coulomb friction (NDF's value). Bullet multiplies the two bodies' values."""
    object_spinning_friction: float = nonneg(0.003)
    """Torsional friction about the contact normal; lets a pad pinch resist rotation."""
    object_rolling_friction: float = nonneg(0.0001)
    """Rolling resistance; small, keeps round objects from rolling forever."""
    object_linear_damping: float = nonneg(0.1)
    """Linear velocity damping (1/s); mild, unlike NDF's heavy damping that slows falls."""
    object_angular_damping: float = nonneg(0.1)
    """Angular velocity damping (1/s)."""
    table_lateral_friction: float = nonneg(0.5)
    """Table Coulomb friction."""
    finger_lateral_friction: float = nonneg(1.0)
    """Finger pad friction, panda.urdf's value (rubber-like pads)."""
    finger_spinning_friction: float = nonneg(0.1)
    """Finger pad torsional friction, panda.urdf's value."""
    drop_height_m: float = nonneg(0.003)
    """The object is placed this far above the table and dropped, so it starts unloaded."""
    placement_jitter_m: float = nonneg(0.0)
    """Std of a seeded xy offset of the placement (0 puts the object at the table centre)."""
    settle_max_steps: int = nonneg(240)
    """Upper bound on the settling steps after the drop."""
    settle_lin_vel_mps: float = positive(0.002)
    """Settled once the object's linear speed is below this ..."""
    settle_ang_vel_rps: float = positive(0.02)
    """... and its angular speed below this."""
    hand_max_force_n: float = positive(300.0)
    """Force limit of the constraint that drives the free-floating hand."""
    gripper_force_n: float = positive(40.0)
    """Closing force per finger (the Panda hand's continuous force is 70 N in total)."""
    finger_speed_mps: float = positive(0.1)
    """Closing speed of each finger (the real hand is slower; faster keeps trials short)."""
    finger_open_margin_m: float = nonneg(0.0)
    """Fingers open to min(opening_m + margin, 0.08) before the approach. 0 because a
    grasp's opening_m already includes its clearance (surfgrasp.objects); a wider hand
    hits the wall with the finger inside a mug's handle hole."""
    pregrasp_offset_m: float = nonneg(0.08)
    """Pre-grasp = G moved back by this along its approach axis (-z of G)."""
    approach_speed_mps: float = positive(0.2)
    """Hand speed from pre-grasp to grasp and when lifting."""
    approach_collisions: bool = True
    """True: real approach with hand-object collisions on. False: NDF mode, collisions off
    until the hand is at G, then on before closing."""
    close_max_s: float = positive(0.8)
    """Longest closing phase; it ends earlier once the fingers stall."""
    squeeze_s: float = nonneg(0.15)
    """Time the closed fingers squeeze before lifting, so contact forces build up."""
    lift_height_m: float = positive(0.2)
    """How far the hand rises (>= 0.20 m)."""
    hold_s: float = nonneg(0.5)
    """Hold time at the top before success is decided."""
    success_lift_fraction: float = fraction(0.8)
    """Success needs the object to rise by at least this fraction of lift_height_m ..."""
    success_contact_dist_m: float = nonneg(0.002)
    """... and each finger to be within this distance of the object (NDF: 2 mm)."""
    closed_gap_m: float = nonneg(0.002)
    """A finger gap below this after closing means nothing is held (closed on air)."""


@dataclass
class ScanConfig:
    """Viewpoints and sensor model of the scanning (wrist) camera.

    Viewpoints are fixed relative to the table centre, independent of the object pose.
    """

    num_views: int = nonneg(6)
    """Views evenly spaced in azimuth on a ring around the look-at point."""
    ring_radius_m: float = positive(0.45)
    """Horizontal distance of the ring views from the look-at point."""
    elevation_rad: float = ranged(0.6, ge=-1.5707963267948966, le=1.5707963267948966)
    """Elevation of the ring views above the horizontal plane of the look-at point."""
    azimuth_offset_rad: float = finite(0.0)
    """Azimuth of the first ring view (about +z of W, from +x)."""
    top_view: bool = True
    """Add one view from straight above (sees the inside of mugs and bowls)."""
    top_height_m: float = positive(0.45)
    """Height of the top view above the look-at point."""
    look_at_height_m: float = finite(0.06)
    """Look-at point: the table centre raised by this (about half an object height)."""
    width_px: int = at_least(1, 160)
    """Image width; small because ER_TINY_RENDERER runs on the CPU."""
    height_px: int = at_least(1, 120)
    """Image height."""
    fov_y_rad: float = ranged(0.785398, gt=0, lt=3.141592653589793)
    """Vertical field of view (45 deg)."""
    near_m: float = positive(0.05)
    """Near clipping plane."""
    far_m: float = positive(2.0)
    """Far clipping plane."""
    noise_std_m: float = nonneg(0.0)
    """Depth noise std at 1 m; the std grows with depth^2 (structured-light model)."""
    noise_std_min_m: float = nonneg(0.0)
    """Depth-independent part of the depth noise std."""
    outlier_neighbors: int = at_least(1, 16)
    """Statistical outlier removal: neighbours considered per point."""
    outlier_std_ratio: float = positive(2.0)
    """Statistical outlier removal: keep points within this many std of the mean distance."""
    voxel_size_m: float = nonneg(0.003)
    """Voxel downsampling size of the merged cloud (0 disables)."""
