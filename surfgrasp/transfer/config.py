"""Typed configuration of grasp transfer (stages `transfer`, `precision`; the CLI).

Lengths are metres unless a name says ``_units`` (model units), angles degrees where a
name says ``_deg``. Values live in conf/transfer/; these dataclasses only give them types.
No torch import: the config schema, and with it every stage, imports this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from omegaconf import MISSING

from surfgrasp.config.ranges import at_least, finite, fraction, nonneg, positive, ranged
from surfgrasp.perception.config import SceneConfig
from surfgrasp.training.config import FitConfig, PerturbConfig


@dataclass
class OpeningConfig:
    """How wide the hand opens before the approach (metres)."""

    # opened by the cloud; others keep their own
    surfaces: list[str] = field(default_factory=lambda: ["cylinder"])
    # NOCS's own rule: the surfaces on which its grasps open by the cloud (stage `tune`
    # chooses it on NOCS's val trials, as it chooses ``surfaces`` on ours')
    nocs_surfaces: list[str] = field(default_factory=lambda: ["cylinder"])
    clearance_m: float = nonneg(0.007)  # free space each side of the material, as the expert grasps
    finger_half_width_m: float = positive(0.011)  # the Panda pad is 2.2 cm wide along x of G
    finger_reach_m: float = nonneg(0.05)  # how far before the pads (along -z of G) the fingers sweep
    pad_half_length_m: float = nonneg(0.009)  # the pad spans +-9 mm along z of G around the origin
    min_opening_m: float = nonneg(0.01)  # never open less than this


@dataclass
class FeasibilityConfig:
    """Is a grasp executable on the cloud (transfer/feasibility.py)?"""

    min_pad_points: int = nonneg(3)  # cloud points between the open pads, at least (fewer: closing on air)
    max_contact_points: int = nonneg(2)  # cloud points in the open hand's swept volume, at most
    margin_m: float = nonneg(0.002)  # the hand's boxes shrunk by this on every side


class Select(str, Enum):
    """Which kept candidate gives our grasp (transfer/ours.py ``select_grasp``)."""

    best = "best"  # the lowest fit error (the paper)
    feasible = "feasible"  # the lowest fit error among those that pass transfer/feasibility.py


class AutoRule(str, Enum):
    """How ``--surface auto`` picks among the surfaces' best grasps (transfer/auto.py)."""

    calibrated_feasible = "calibrated_feasible"
    calibrated = "calibrated"
    raw_feasible = "raw_feasible"
    raw = "raw"


@dataclass
class AutoConfig:
    """Group `auto`: ``--surface auto`` and stage `auto`, which calibrates each surface
    model's fit error on val and measures how often the pick lifts (pipeline/auto.py)."""

    # The rule in force; stage `auto` keeps it unless another rule lifts at least ``min_gain``
    # more val objects (as stage tune's tune.min_gain: a one-object gain is noise)
    rule: AutoRule = AutoRule.calibrated_feasible
    min_gain: int = at_least(1, 2)
    ridge: float = nonneg(1.0)  # L2 penalty on each logistic calibration's two slopes
    val_objects: int = nonneg(0)  # val objects per family (0: all)
    test_objects: int = nonneg(8)  # test objects per family (0: all), each at its first scanned yaw
    # groups of data.prepare.external (e.g. the real development set): each group's test objects
    # are scored apart from test, at their first scanned yaw; its val objects join val
    groups: list[str] = field(default_factory=list)
    processes: int = at_least(1, 2)  # fit and lift-trial worker processes; results do not depend on it
    trace_objects: int = nonneg(3)  # objects per split drawn into the trace with every surface's grasp


@dataclass
class RowSpec:
    """One row of the paper's Table 3: the test objects of some families, one surface model.
    Its candidate pattern and the surface's fitting settings are chosen on val (stage
    `tune`, surfgrasp/transfer/choices.py), not here."""

    families: list[str] = MISSING
    surface: str = MISSING  # handle, rim or cylinder
    group: str = ""  # objects of this group only (data.prepare.external's group; "": the others)
    expert: bool = False  # also method `expert`: each object's annotated grasp (an upper bound)


@dataclass
class CandidateConfig:
    """Candidate frames around the object from the demonstrated object-level grasp location."""

    # "ring", "radial", "side" or "top" (candidates.py); per object from the val choices (choices.py)
    pattern: str = "ring"
    # "side"/"radial": radius of a line that meets material; "top": depth of the top band
    surface_band_m: float = positive(0.01)
    count: int = at_least(1, 12)  # candidates on the ring (paper: 12)
    yaw_step_deg: float = finite(30.0)  # yaw between neighbours (paper: 30 deg)
    yaw_offset_deg: float = finite(0.0)  # yaw of the first candidate relative to the world's +x
    scale_by_size: bool = True  # scale the demo's height and radial offset by cloud size / anchor size
    # radial size = this quantile of horizontal distances from the centroid
    size_quantile: float = fraction(0.95)


@dataclass
class NocsConfig:
    """NOCS baseline (docs/baselines.md): the cloud normalised per axis into [0, 1]^3, given
    the canonical pose with a yaw error; the grasp from one representative per family."""

    yaw_errors_deg: list[float] = ranged(factory=lambda: [0.0, 20.0, 40.0, 60.0, 80.0], ge=0, le=180)
    representative_split: str = "val"  # each family's representative: its first object of this split
    representative_points: int = at_least(10, 20000)  # samples of its mesh: its canonical cloud
    # NOCS runs on each object's first this many scanned yaws (of sim.scan_yaws; 0: all). Its
    # variable is the yaw error of the given pose, not the scan, and every error column costs
    # a lift trial per object: 1 gives n = objects per cell, the paper's n.
    scan_yaws: int = nonneg(1)


def _expert_perturbation() -> PerturbConfig:
    # The release's se(3) noise and initial scale range; no 180 deg flip (docs/baselines.md).
    return PerturbConfig(n_per_base=8, se3_std=0.2, scale_min=0.5, scale_max=2.0)


@dataclass
class PrecisionConfig:
    """Stage `precision` (Table 2) on the mug test split's expert handle grasps."""

    surface: str = "handle"
    families: list[str] = field(default_factory=lambda: ["mug"])
    yaws_deg: list[float] = finite(factory=lambda: [0.0, 10.0, 20.0, 30.0, 40.0])
    # Table 2's columns, each one entry of surfgrasp.pipeline.precision.METHODS
    methods: list[str] = field(default_factory=lambda: ["ours", "ours-ring", "naive"])
    # ours: candidates drawn around each mug's expert grasp at yaw 0 (the base frame, model units)
    candidates: PerturbConfig = field(default_factory=_expert_perturbation)
    timing_counts: list[int] = at_least(1, factory=lambda: [8, 12])  # ring candidate counts timed
    timing_objects: int = nonneg(4)  # objects timed per count (0: all)
    pos_norm_cm: float = nonneg(0.0)  # position error that counts as 1 when normalising (0: table max)
    rot_norm_deg: float = nonneg(0.0)  # orientation error that counts as 1 (0: table max)


@dataclass
class TransferConfig:
    """Grasp transfer: candidates, batched fitting, acceptance, the baselines."""

    seed: int = nonneg()
    candidates: CandidateConfig = field(default_factory=CandidateConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    max_fit_error: float = positive(0.05)  # best candidate's fit error (model units) above this: no grasp
    # which kept candidate gives the grasp; stage `tune` chooses per surface on val
    select: Select = Select.best
    # the checks of a grasp on the cloud: transfer.select's "feasible", --surface auto, the CLI's output
    feasibility: FeasibilityConfig = field(default_factory=FeasibilityConfig)
    max_opening_m: float = positive(0.08)  # the Panda hand opens at most 8 cm
    max_points: int = at_least(10, 200_000)  # clouds larger than this are rejected (the CLI's --max-points)
    processes: int = at_least(
        1, 1
    )  # stage transfer: single-threaded worker processes (results do not depend on it)
    # clouds of one surface model and fit setting fitted in one optimisation by stages
    # transfer, tune and auto (fit_many): each as if alone, up to float rounding
    batch_objects: int = at_least(1, 8)
    trace_snapshots: int = nonneg(5)  # optimisation snapshots per object drawn into the trace
    trace_surface_points: int = nonneg(600)  # model-surface points per drawn candidate
    rows: dict[str, RowSpec] = field(default_factory=dict)
    opening: OpeningConfig = field(default_factory=OpeningConfig)
    nocs: NocsConfig = field(default_factory=NocsConfig)
    precision: PrecisionConfig = field(default_factory=PrecisionConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)  # raw scene clouds: table removal, clustering
