"""Typed configuration schemas of the simulation (usable as Hydra structured configs).

All lengths are metres, times seconds, angles radians, forces newtons, masses kilograms.
"""

from dataclasses import dataclass, field
from enum import Enum

from surfgrasp.config.ranges import at_least, finite, fraction, nonneg, positive, ranged
from surfgrasp.perception.config import SceneConfig


@dataclass
class Material:
    """What an object of one family is made of (SimConfig.materials)."""

    density_kg_m3: list[float] = ranged(factory=lambda: [1000.0, 1000.0], gt=0, pair=True)
    """Density range of the object's solid (its watertight mesh), drawn uniformly per trial:
    mass = mesh volume x density. A hollow mug's mesh is its ceramic walls; a bottle's or a
    box's mesh is closed over its contents, so its density is the filled object's mean."""


class PartKind(str, Enum):
    """How a surface type's part region is built from an object's expert grasp (eval/parts.py)."""

    pose = "pose"  # within the tolerances of the expert grasp pose (a handle)
    rim = "rim"  # the expert grasp turned about the rim's axis (rotationally symmetric)
    side = "side"  # approach across the side, the grasp centre between height fractions


@dataclass
class PartRegion:
    """Where a grasp must be to count for one surface type (docs/method.md#evaluation)."""

    kind: PartKind = PartKind.pose
    angle_tol_deg: float = ranged(45.0, gt=0, le=180)
    """The grasp's rotation within this of the expert's, up to the hand's 180 deg symmetry
    about its approach axis (pose, rim); side: the approach within this of horizontal."""
    position_tol_m: float | None = positive(None)
    """pose, rim (required there): the grasp centre within this of the expert grasp's."""
    height_fracs: list[float] | None = ranged(None, ge=0, le=1, pair=True)
    """side (required there): the grasp centre's height as a fraction of the object's height."""

    def __post_init__(self) -> None:
        kind = PartKind(self.kind)
        need = "height_fracs" if kind is PartKind.side else "position_tol_m"
        extra = "position_tol_m" if kind is PartKind.side else "height_fracs"
        if getattr(self, need) is None:
            raise ValueError(f"a '{kind.value}' part region needs {need}")
        if getattr(self, extra) is not None:
            raise ValueError(f"a '{kind.value}' part region does not use {extra}")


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
    """Mass of an object whose family has no entry in ``materials`` (a user's mesh in
    ``surfgrasp try``; every object under ``sim=lenient``). NDF uses 0.01 kg, which makes
    any pinch hold."""
    materials: dict[str, Material] = field(default_factory=dict)
    """Per object family: its density range; mass = mesh volume x a density drawn per trial."""
    weigh_by_material: bool = True
    """False: every object weighs ``object_mass_kg`` (``sim=lenient``)."""
    object_friction: list[float] = ranged(factory=lambda: [0.5, 0.5], ge=0, pair=True)
    """Object Coulomb friction, drawn uniformly per trial (NDF: 0.5). Bullet multiplies the
    two bodies' values, so with the pads' 1.0 this is the pad-object coefficient."""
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
    finger_spinning_friction: float = nonneg(0.005)
    """Finger pad torsional friction (m). Bullet combines it as finger x object friction +
    object spinning x finger friction, the torque per newton of grip about the pad normal.
    Coulomb's for a pad patch of radius a is (2/3) mu a: about 3-5 mm for the Panda's 2 cm
    pad. panda.urdf's 0.1 holds 3 Nm per finger, so a pinch held any object however far
    from its centre of mass (``sim=lenient`` keeps it)."""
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
    gripper_force_n: float = positive(35.0)
    """Closing force per finger: the Panda hand's rated continuous force is 70 N in total."""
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
    transport_distance_m: float = nonneg(0.3)
    """After the hold, the hand carries the object this far sideways (+x of W) and stops
    (0: no transport). A grasp far from the centre of mass swings or slips here."""
    transport_time_s: float = positive(0.6)
    """Duration of the transport, on a minimum-jerk profile: 0.3 m in 0.6 s peaks at
    0.94 m/s and 4.8 m/s^2 (the Panda's Cartesian limits are 1.7 m/s and 13 m/s^2)."""
    transport_settle_s: float = nonneg(0.3)
    """Time at rest after the stop before slip and swing are measured."""
    max_slip_m: float = positive(0.05)
    """The object's displacement relative to the hand over the transport above this fails
    (more than two pad widths: the grasp has slid off where it closed)."""
    max_swing_deg: float = ranged(45.0, gt=0, le=180)
    """The object's rotation relative to the hand over the transport above this fails (a
    mug tilted so far spills; a box so turned cannot be set down upright)."""
    trial_seed: int = nonneg(0)
    """With each object's name and yaw index, seeds its trials' mass and friction: every
    method's grasp on one scan meets the same object (eval/attempts.py)."""
    check_parts: bool = True
    """A trial whose grasp is not on the part its row asks for fails (eval/parts.py)."""
    parts: dict[str, PartRegion] = field(default_factory=dict)
    """Per surface type: its part region."""
    success_lift_fraction: float = fraction(0.8)
    """Success needs the object to rise by at least this fraction of lift_height_m ..."""
    success_contact_dist_m: float = nonneg(0.002)
    """... and each finger to be within this distance of the object (NDF: 2 mm)."""
    closed_gap_m: float = nonneg(0.002)
    """A finger gap below this after closing means nothing is held (closed on air)."""


class Segmentation(str, Enum):
    """How a scan picks the object's pixels out of the rendered views (ScanConfig.segmentation)."""

    scene = "scene"  # as a robot does: every pixel, then table removal and clustering (perception/scene.py)
    mask = "mask"  # the simulator's segmentation mask (ground truth no real sensor has)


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
    depth_noise: bool = True
    """The RGB-D sensor model below (axial and lateral noise, quantisation, edge dropouts);
    false: the renderer's exact depth."""
    axial_std_m: float = nonneg(0.0012)
    """Axial noise std sigma_z(z) = a + b (z - z0)^2 (z: depth in metres): a. Nguyen, Izadi
    and Lovell, "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking",
    3DIMPVT 2012 (their fit: a = 0.0012 m, b = 0.0019 /m, z0 = 0.4 m)."""
    axial_std_quad_per_m: float = nonneg(0.0019)
    """Axial noise: b of sigma_z(z) = a + b (z - z0)^2 (Nguyen et al. 2012)."""
    axial_std_z0_m: float = nonneg(0.4)
    """Axial noise: z0, the depth of the least noise (Nguyen et al. 2012)."""
    lateral_std_per_m: float = nonneg(0.8 / 585)
    """Lateral noise std per metre of depth, sigma_L = k z, a Gaussian offset of the
    back-projected point along x and y of Cam: about 0.8 px on the Kinect's 585 px focal
    length (Nguyen et al. 2012), so it does not depend on the render resolution."""
    quant_step_per_m: float = nonneg(0.00285)
    """Depth quantisation c: disparity in 1/8 px steps gives depth steps q(z) = c z^2 (2.85 mm
    at 1 m): depths are rounded in disparity, onto z = 1 / (c m) for whole m, whose step at z is
    c z^2. Khoshelham and Elberink, "Accuracy and Resolution
    of Kinect Depth Data for Indoor Mapping Applications", Sensors 2012. 0 disables."""
    edge_jump_m: float = positive(0.02)
    """A pixel whose 3x3 neighbourhood spans a depth jump above this is a depth edge ..."""
    edge_dropout: float = fraction(0.5)
    """... and a sensor pixel there returns no depth with this probability, as stereo and
    structured-light sensors lose depth at occlusion boundaries. A render pixel at an edge
    is dropped with edge_dropout x min(1, f / sensor_focal_px) (f: the render's focal length
    in pixels): the sensor's dropout band is about one of its own pixels wide, and one render
    pixel of the 160 x 120 views covers about four Kinect pixels, so dropping every edge
    render pixel at edge_dropout would take a band four times as wide and most of a thin
    handle (found on the val mugs: median fit error 0.048 against 0.015 without dropouts)."""
    sensor_focal_px: float = positive(585.0)
    """Focal length (px) of the sensor whose noise is modelled: the Kinect's 585 (Nguyen et
    al. 2012), the scale of the lateral noise and the edge dropout band."""
    segmentation: Segmentation = Segmentation.scene
    """scene: the object is the largest cluster above the table plane in the cloud of every
    pixel (perception/scene.py, as on a robot); mask: the simulator's segmentation mask."""
    segment: SceneConfig = field(default_factory=SceneConfig)
    """Table plane removal and clustering of segmentation = scene."""
    outlier_neighbors: int = at_least(1, 16)
    """Statistical outlier removal: neighbours considered per point."""
    outlier_std_ratio: float = positive(2.0)
    """Statistical outlier removal: keep points within this many std of the mean distance."""
    voxel_size_m: float = nonneg(0.003)
    """Voxel downsampling size of the merged cloud (0 disables)."""

    def __post_init__(self) -> None:
        try:
            self.segmentation = Segmentation(self.segmentation)
        except ValueError:
            allowed = ", ".join(s.value for s in Segmentation)
            raise ValueError(
                f"sim.scan.segmentation = {self.segmentation!r}: must be one of {allowed}"
            ) from None
