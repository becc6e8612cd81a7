"""Typed schema of the configuration composed from conf/ into params.yaml.

Values live in conf/ (the single source of truth); these dataclasses only give them
types, so a misspelt or unknown key fails when the config is composed or loaded.
Fields without a default are ``MISSING`` and must come from conf/.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from omegaconf import MISSING

from surfgrasp.config.inputs import InputLimits
from surfgrasp.config.ranges import at_least, finite, fraction, name_error, nonneg, positive, ranged
from surfgrasp.models.config import ModelConfig
from surfgrasp.ndf.config import NdfConfig
from surfgrasp.objects.import_config import ImportConfig
from surfgrasp.objects.params import FamilyParams
from surfgrasp.sim.config import ScanConfig, SimConfig
from surfgrasp.training.config import ScalePrior, TrainConfig
from surfgrasp.transfer.config import AutoConfig, TransferConfig


@dataclass
class SplitCount:
    """How many objects of one family to generate for training, validation and testing."""

    train: int = nonneg(0)
    val: int = nonneg(0)  # transfer settings are chosen on these (stage `tune`)
    test: int = nonneg(0)  # Table 2/3 objects, from their own seed stream (PrepareConfig.test_seed)


@dataclass
class SplitCounts:
    """Objects per family and split; no two objects share a seed (prepare checks it)."""

    mug: SplitCount = MISSING
    bowl: SplitCount = MISSING
    bottle: SplitCount = MISSING
    can: SplitCount = MISSING
    box: SplitCount = MISSING
    bag: SplitCount = MISSING
    headphones: SplitCount = MISSING
    prim_cylinder: SplitCount = MISSING
    prim_cuboid: SplitCount = MISSING
    cup: SplitCount = MISSING  # about half a mug's size (train: widens the handle and rim models)
    pitcher: SplitCount = MISSING


@dataclass
class MeshPart:
    """A further mesh file of one object (a handle stored apart from its mug's body), placed
    in the frame of the source's file before the import joins and repairs them."""

    path: str = MISSING  # as ExternalSource.path
    xyz: list[float] = finite(factory=lambda: [0.0, 0.0, 0.0])  # offset, file units
    rpy_deg: list[float] = finite(factory=lambda: [0.0, 0.0, 0.0])  # about x, y, z (fixed axes), in turn


@dataclass
class ExternalSource:
    """A mesh file or a folder of meshes (OBJ/STL/PLY/GLB, or the ShapeNet layout)."""

    # relative to the project root, or "<package>:<path inside the installed package>"
    # (pybullet_data, or the asset packages of requirements-assets.txt)
    path: str = MISSING
    family: str = MISSING  # the family the objects stand in for (selects Table 3 rows)
    split: str = "test"  # "train", "val" or "test"
    # "" joins the family's rows; any other name keeps the object to the rows of that group
    # (transfer.rows.<row>.group), as the real development set's `real`
    group: str = ""
    # expert grasps annotated in the canonical frame: a YAML file (data/real/README.md)
    grasps: str | None = None
    parts: list[MeshPart] = field(default_factory=list)  # further files of a one-file source
    name: str | None = None  # object name; a folder source appends the file stem
    scale: float | None = positive(None)  # metres per mesh unit; exclusive with target_height_m
    target_height_m: float | None = positive(None)  # rescale so the upright height is this
    y_up: bool = False  # ShapeNet meshes are y-up and need a rotation to z-up
    yaw_deg: float = finite(0.0)  # turn about z so a handle points to +x (the canonical frame)

    def config_errors(self) -> list[str]:
        """The name becomes data/meshes/<name>/: it must stay inside that folder."""
        if self.name is None:
            return []
        err = name_error("name", self.name)
        return [err] if err else []


@dataclass
class GraspLocations:
    """Where the demonstrated object-level grasp sits on each object type: the candidate
    pattern of surfgrasp/transfer/candidates.py that carries it ("ring": around the vertical
    axis at the demo's height and offset; "top": at the object's top, approaching down, as a
    bag's strap apex; "side": behind the near face met along the approach, as a box's side;
    "radial": on the material met along the radial line, as a headphone's ear cups). The paper
    gives its method "the provided grasp pose for each object type"; this is that input.
    Whether the transfer uses it or the plain ring is decided on val (stage `tune`)."""

    mug: str = "ring"
    bowl: str = "ring"
    bottle: str = "ring"
    can: str = "ring"
    box: str = "ring"
    bag: str = "ring"
    headphones: str = "ring"
    prim_cylinder: str = "ring"
    prim_cuboid: str = "ring"
    cup: str = "ring"
    pitcher: str = "ring"


@dataclass
class PrepareConfig:
    """Stage `prepare`: procedural and external object meshes."""

    seed: int = nonneg()  # seed stream of the train and val objects
    test_seed: int = nonneg()  # seed stream of the test objects (their own, see prepare.split_seed)
    counts: SplitCounts = MISSING
    grasp_locations: GraspLocations = field(default_factory=GraspLocations)
    families: FamilyParams = MISSING
    external: list[ExternalSource] = field(default_factory=list)
    mesh_import: ImportConfig = field(
        default_factory=ImportConfig
    )  # repair and collision parts of external meshes
    trace_objects: int = nonneg()  # objects drawn into the trace per family
    # procedural objects generated at the same time (worker processes); each is seeded on its
    # own, so the objects do not depend on it
    processes: int = at_least(1)


class Split(str, Enum):
    """An object's split in data/meshes/index.json (compares equal to its name)."""

    train = "train"
    val = "val"
    test = "test"


@dataclass
class SdfConfig:
    """Stage `sample`: DeepSDF-style SDF samples per mesh (docs/method.md#training)."""

    seed: int = nonneg()
    num_samples: int = at_least(1)  # signed-distance samples per mesh
    near_fraction: float = fraction()  # share of samples perturbed around the surface
    variance: float = positive()  # DeepSDF perturbation variance, unit-sphere units
    variance_scale: float = positive()  # multiplier for local surfaces (the seed used 15)
    uniform_padding: float = nonneg()  # uniform samples fill the bounding sphere x (1 + this)
    num_surface_points: int = at_least(1)  # on-surface points with normals per mesh
    sign_rays: int = at_least(1)  # rays voted per query for the inside/outside sign
    trace_objects: int = nonneg()  # objects whose sample clouds go into the trace
    # splits whose objects are sampled: the training data (train) and Table 1's shapes (stage
    # align takes each category's first objects that have samples); no stage reads test SDFs
    splits: list[Split] = field(default_factory=lambda: [Split.train, Split.val])


@dataclass
class DataConfig:
    prepare: PrepareConfig = MISSING
    sdf: SdfConfig = MISSING


@dataclass
class TrackingConfig:
    """Where runs and traces go. Changing these never changes an artifact."""

    mlflow: bool = MISSING  # log runs to MLflow
    tracking_uri: str = MISSING  # "" = sqlite database at the project root; env MLFLOW_TRACKING_URI wins
    experiment: str = MISSING  # MLflow experiment name
    rerun: bool = MISSING  # write .rrd traces (env RERUN=off also disables)


@dataclass
class SurfaceSpec:
    """One surface model: its demonstration, its training objects and its sphere."""

    families: list[str] = MISSING  # training objects: these families' train split
    anchor: str = MISSING  # object whose demonstrated grasp defines the frames D and A
    # Demonstrated grasp T_obj_grasp on the anchor (4x4, metres); null = the anchor's
    # expert grasp of this surface from its generator metadata.
    T_obj_grasp: list[list[float]] | None = None
    # Each training object in its own expert grasp frame (the cylinder model's
    # "grasps pre-aligned"); otherwise every object is placed by the anchor's grasp.
    pre_aligned: bool = MISSING
    # Objects of other sizes (cups to pitchers): each object's D at the demo's height and
    # offset scaled by its size relative to the anchor's, as candidates are placed on a cloud,
    # its samples kept within a sphere scaled alike, and its scale code starting at 1 / size
    # (pipeline/train.py size_placements). Off: every object at the anchor's D, codes at 1.
    place_by_size: bool = MISSING
    size_quantile: float = fraction()  # the radial size's quantile (transfer.candidates.size_quantile)
    sphere_radius_m: float = positive()  # the local surface: radius r of the sphere in metres
    keep_radius_factor: float = positive()  # samples kept within this x r of D (alignment moves the sphere)
    max_samples_per_shape: int = at_least(1)  # cap on kept samples per training object
    loop: TrainConfig = MISSING

    def config_errors(self) -> list[str]:
        """The anchor names a folder of data/meshes/: it must stay inside it."""
        err = name_error("anchor", self.anchor)
        return [err] if err else []


@dataclass
class SurfacesConfig:
    handle: SurfaceSpec = MISSING
    rim: SurfaceSpec = MISSING
    cylinder: SurfaceSpec = MISSING


@dataclass
class TrainStageConfig:
    """Stages `train` (one model per surface) and `train_ablation`."""

    seed: int = nonneg()
    surfaces: SurfacesConfig = MISSING
    snapshots: int = nonneg()  # aligned-surface snapshots drawn into the trace over training
    log_every: int = at_least(1)  # steps between MLflow loss points
    # models trained at the same time, each in its own process (surfgrasp/pipeline/parallel.py);
    # the models do not depend on it
    processes: int = at_least(1)
    # torch CPU threads of each training (0: torch's default); fixed, so that a model is the
    # same whether it trains alone or beside others
    torch_threads: int = nonneg()


@dataclass
class AlignConfig:
    """Stage `align`: whole-object self-alignment, the paper's Table 1 (docs/align.md)."""

    seed: int = nonneg()
    categories: list[str] = MISSING  # families aligned, one model per family and repetition
    # first objects of each family (all splits; fewer if it has fewer); the first is the anchor
    shapes_per_category: int = at_least(2)
    repeats: int = at_least(1)  # repetitions (new perturbations, init, samples); paper: 5
    # perturbation: rotation about a random axis, angle U(0, this)
    max_angle_deg: float = ranged(ge=0, le=180)
    max_translation: float = nonneg()  # perturbation: translation length U(0, this), unit-sphere units
    max_samples_per_shape: int = at_least(1)  # SDF samples kept per shape (memory and speed)
    grid_resolution: int = at_least(2)  # marching-cubes grid points per axis
    # grid cube [-e, e]^3 in A: the unit sphere plus room for misalignment
    grid_half_extent: float = positive()
    # reconstructions cut to this ball: outside it no sample constrains the SDF
    recon_radius: float = positive()
    # torch CPU threads of each training (0: torch's default); 1 avoids oversubscribing a busy CPU
    torch_threads: int = nonneg()
    # (category, repetition) trainings at the same time, one worker process each; results do
    # not depend on it
    processes: int = at_least(1)
    chamfer_points: int = at_least(1)  # surface points per mesh in the Chamfer distance (paper: 10,000)
    saved_meshes: int = nonneg()  # reconstructions written to artifacts/align per family (first repeat)
    snapshots: int = nonneg()  # aligned-cloud snapshots drawn into the trace per training
    log_every: int = at_least(1)  # steps between MLflow loss points
    loop: TrainConfig = MISSING  # sphere_radius must hold a perturbed unit-sphere object; fix_scale true


@dataclass
class SimSection(SimConfig):
    """Group `sim`: the PyBullet scene (SimConfig) plus the scanning camera of stage `scan`."""

    scan: ScanConfig = field(default_factory=ScanConfig)
    scan_seed: int = nonneg()  # stage `scan`: the val/test objects' yaws and depth noise
    scan_yaws: int = at_least(
        1
    )  # stage `scan`: seeded random yaws per val/test object (Table 3 n = objects x this)
    scan_processes: int = at_least(1, 1)  # stage `scan`: worker processes; the scans do not depend on it


@dataclass
class EvaluateConfig:
    """Stage `evaluate`: PyBullet lift trials of every transferred grasp (Table 3)."""

    processes: int = at_least(1)  # worker processes; results do not depend on it
    record_every_steps: int = nonneg()  # trajectory sampling of each trial for the trace (0: none)
    trace_points: int = at_least(1)  # surface points drawing each object in the trace
    # the report's lenient column: every grasp lifted again under these settings
    # (conf/sim/lenient.yaml: no part check, fixed mass and friction, no transport)
    lenient: SimSection = MISSING


@dataclass
class TuneConfig:
    """Stage `tune`: the transfer settings chosen on the val split (pipeline/tune.py)."""

    yaws: int = nonneg()  # val yaws per object used (0: all sim.scan_yaws)
    # per surface: the scale codes' centre (transfer.fit.scale_prior), anchor and/or measured
    scale_prior: list[ScalePrior] = field(default_factory=lambda: [ScalePrior.anchor, ScalePrior.measured])
    sphere_radius: list[float] = positive()  # per surface; model units (transfer.fit.sphere_radius)
    prune_keep: list[int] = at_least(1)  # per surface; candidates kept after pruning
    max_fit_error: list[float] = positive()  # acceptance thresholds, model units
    # every step moves off the value in force (the configured one, or the step before's)
    # only when another value has at least this many more successful val trials (1: any gain)
    min_gain: int = at_least(1, 2)
    # a row keeps its own scale_prior / sphere_radius only when its val trials succeed at
    # least this many more times with it than with its surface's pooled choice
    row_margin: int = at_least(1, 2)
    processes: int = at_least(1)  # fit and lift-trial worker processes


@dataclass
class AblationConfig:
    """Ablation ``model.hyper.mode``: a second model of each of ``surfaces`` trained exactly
    as stage train does but with this Hyper-Net mode (stage `train_ablation`); stage
    transfer runs it as method ``ours-<mode>`` on ``rows`` (each object's first yaw)."""

    hyper_mode: str = MISSING  # "full" (the release's), "film" or "lowrank" (models/hypernet.py)
    surfaces: list[str] = MISSING  # dvc.yaml's train_ablation items
    rows: list[str] = MISSING  # Table 3 rows that run it


@dataclass
class ReportConfig:
    """Stage `report`."""

    experiment_note: str = MISSING  # which experiment config the report was made with


@dataclass
class Config:
    """The whole configuration, as in params.yaml."""

    seed: int = nonneg()
    device: str = MISSING  # "cpu" or "cuda[:N]"
    # true once composition checked the config (config/compose.py); no stage reads it
    validated: bool = True
    data: DataConfig = MISSING
    model: ModelConfig = MISSING
    train: TrainStageConfig = MISSING
    sim: SimSection = MISSING
    transfer: TransferConfig = MISSING
    align: AlignConfig = MISSING
    evaluate: EvaluateConfig = MISSING
    tune: TuneConfig = MISSING
    auto: AutoConfig = MISSING  # --surface auto and stage `auto` (transfer/auto.py)
    ablation: AblationConfig = MISSING
    report: ReportConfig = MISSING
    ndf: NdfConfig = MISSING  # the NDF baseline (surfgrasp/ndf/config.py)
    tracking: TrackingConfig = MISSING
    inputs: InputLimits = MISSING  # the CLI's limits on mesh and cloud files
