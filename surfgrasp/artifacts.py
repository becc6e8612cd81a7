"""The one place that names every workspace folder and file, and reads and writes the
records stages hand to each other; dvc.yaml declares the same paths.

Stages, the CLI and the package find their inputs and outputs only through this module,
so a name or a format changes in one place. It imports nothing but numpy and
:mod:`surfgrasp.io`, so every stage can use it without pulling in another stage's code.

Layout (below the project root):

- ``data/meshes/index.json`` and ``data/meshes/<object>/{mesh.obj, meta.json,
  collision/part_000.obj ...}`` (stage prepare; objects/io.py writes the folders)
- ``data/sdf/<object>.npz`` (sample): :class:`SdfSamples`
- ``artifacts/models/<surface>/{model.safetensors, config.json, codes.safetensors,
  codes.json, demo.json, training_grasps.json}`` (train)
- ``artifacts/checkpoints/<surface>/`` (train's resume scratch, not a DVC output)
- ``artifacts/models/ndf/{model.safetensors, config.json, train.json}`` (train_ndf; its
  resume scratch in ``artifacts/checkpoints/ndf/``)
- ``artifacts/ablation_models/<surface>/`` (train_ablation: the hyper-mode ablation)
- ``artifacts/scans/<object>__yaw<k>.npz`` (scan): :class:`ScanRecord`; a test object's
  ``<object>__yaw0__ideal.npz``, its first yaw sensed ideally (the sensing ablation)
- ``artifacts/tune/{choices.json, trials.json}`` (tune: the settings chosen on val)
- ``artifacts/transfer/grasps.json`` (transfer), ``artifacts/precision/table2.md``
- ``artifacts/align/{table1.md, results.json, meshes/<family>/<object>.obj}`` (align)
- ``artifacts/evaluate/trials.json`` (evaluate), ``artifacts/report/report.md`` (report)
- ``metrics/<stage>.json``, ``artifacts/traces/<stage>.rrd``
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from surfgrasp import io

# The repository root is where pyproject.toml and dvc.yaml live.
_MARKERS = ("dvc.yaml", "pyproject.toml")

SURFACES = ("handle", "rim", "cylinder")
"""The surface types: one model folder artifacts/models/<surface>/ each, all written by stage train."""

# -- an object folder (data/meshes/<object>/) ------------------------------------------
MESH_FILE = "mesh.obj"
META_FILE = "meta.json"
COLLISION_DIR = "collision"
INDEX_FILE = "index.json"

# -- a model folder (artifacts/models/<surface>/) ---------------------------------------
MODEL_FILE = "model.safetensors"
MODEL_CONFIG_FILE = "config.json"
CODES_FILE = "codes.safetensors"
CODES_META_FILE = "codes.json"
DEMO_FILE = "demo.json"
TRAINING_GRASPS_FILE = "training_grasps.json"

# -- the NDF baseline's model folder (artifacts/models/ndf/, stage train_ndf) ------------
NDF_MODEL = "ndf"
NDF_TRAIN_INFO_FILE = "train.json"  # training and val shapes, steps, val IoU

GRASPS_FORMAT = "surfgrasp.transfer.grasps/2"

# -- output folders of align and report -------------------------------------------------
ALIGN_RESULTS_FILE = "results.json"
ALIGN_TABLE_FILE = "table1.md"
ALIGN_MESHES_DIR = "meshes"
REPORT_FILE = "report.md"


def collision_part_file(object_dir: Path, i: int) -> Path:
    """``<object>/collision/part_<i>.obj``: the i-th convex collision part."""
    return Path(object_dir) / COLLISION_DIR / f"part_{i:03d}.obj"


def _search_up(start: Path | None) -> Path:
    here = (start or Path.cwd()).resolve()
    for candidate in (here, *here.parents):
        if all((candidate / marker).is_file() for marker in _MARKERS):
            return candidate
    raise FileNotFoundError(f"no surfgrasp project (dvc.yaml + pyproject.toml) above {here}")


def find_root(start: Path | None = None) -> Path:
    """Return the project root: where conf/, params.yaml and the MLflow store live.

    DVC sets ``DVC_ROOT`` for every stage and, in queued experiments, points it at the
    parent repository rather than the temporary copy; otherwise search upward from
    ``start`` (default: the current directory) for dvc.yaml / pyproject.toml.
    """
    env = os.environ.get("DVC_ROOT")
    if env:
        return Path(env).resolve()
    return _search_up(start)


@dataclass(frozen=True)
class Workspace:
    """All artifact locations below one project root (the working copy a stage runs in)."""

    root: Path

    @classmethod
    def here(cls) -> Workspace:
        """The workspace of the current directory (the copy DVC runs the stage in).

        The same upward search as :func:`find_root`, but not ``DVC_ROOT``: in a queued
        experiment that names the parent repository, and a stage must read and write the
        temporary copy it runs in (its outputs are collected from there).
        """
        return cls(_search_up(None))

    # -- configuration -------------------------------------------------------------
    @property
    def params_file(self) -> Path:
        return self.root / "params.yaml"

    @property
    def conf_dir(self) -> Path:
        return self.root / "conf"

    # -- stage prepare -------------------------------------------------------------
    @property
    def meshes_dir(self) -> Path:
        return self.root / "data" / "meshes"

    def object_dir(self, name: str) -> Path:
        return self.meshes_dir / name

    def mesh_file(self, name: str) -> Path:
        """data/meshes/<name>/mesh.obj: the object's visual (and SDF) mesh in its frame O."""
        return self.object_dir(name) / MESH_FILE

    def meta_file(self, name: str) -> Path:
        """data/meshes/<name>/meta.json: family, seed, size and expert grasps."""
        return self.object_dir(name) / META_FILE

    @property
    def index_file(self) -> Path:
        """data/meshes/index.json: every object's family and split."""
        return self.meshes_dir / INDEX_FILE

    # -- stage sample --------------------------------------------------------------
    @property
    def sdf_dir(self) -> Path:
        return self.root / "data" / "sdf"

    def sdf_file(self, name: str) -> Path:
        return self.sdf_dir / f"{name}.npz"

    # -- stage train -----------------------------------------------------------------
    @property
    def models_dir(self) -> Path:
        return self.root / "artifacts" / "models"

    def model_dir(self, surface: str) -> Path:
        """Trained weights, codes, demonstration and transferred training grasps."""
        return self.models_dir / surface

    def checkpoint_dir(self, surface: str) -> Path:
        """Training checkpoints, so an interrupted run resumes: scratch, not a DVC output
        (keyed by params and data, see training/checkpoint.py guard_checkpoints)."""
        return self.root / "artifacts" / "checkpoints" / surface

    # -- stage train_ndf (the NDF baseline; docs/ndf.md) ----------------------------
    @property
    def ndf_model_dir(self) -> Path:
        """artifacts/models/ndf/{model.safetensors, config.json, train.json}."""
        return self.model_dir(NDF_MODEL)

    @property
    def ndf_checkpoint_dir(self) -> Path:
        return self.checkpoint_dir(NDF_MODEL)

    # -- stage train_ablation --------------------------------------------------------
    @property
    def ablation_models_dir(self) -> Path:
        """artifacts/ablation_models/<surface>/: the models trained with ``ablation.hyper_mode``
        (the film/full ablation; each config.json names its mode)."""
        return self.root / "artifacts" / "ablation_models"

    def ablation_model_dir(self, surface: str) -> Path:
        return self.ablation_models_dir / surface

    def ablation_checkpoint_dir(self, surface: str) -> Path:
        return self.root / "artifacts" / "checkpoints" / f"ablation_{surface}"

    # -- stages scan, tune, transfer, precision ------------------------------------
    @property
    def scans_dir(self) -> Path:
        """artifacts/scans/<object>__yaw<k>.npz: merged world-frame clouds of the val and test
        objects, each at ``sim.scan_yaws`` seeded yaws."""
        return self.root / "artifacts" / "scans"

    def scan_file(self, name: str, yaw_index: int = 0) -> Path:
        """The scan of object ``name`` at its ``yaw_index``-th seeded yaw."""
        return self.scans_dir / f"{name}__yaw{yaw_index}.npz"

    def ideal_scan_file(self, name: str) -> Path:
        """A test object's first-yaw scan with ideal sensing (the simulator's mask, exact
        depth): the input of the ablation ``ours-ideal-sensing``."""
        return self.scans_dir / f"{name}__yaw0__ideal.npz"

    @property
    def tune_dir(self) -> Path:
        """artifacts/tune/: choices.json (the val-chosen transfer settings), trials.json."""
        return self.root / "artifacts" / "tune"

    @property
    def choices_file(self) -> Path:
        return self.tune_dir / "choices.json"

    @property
    def auto_dir(self) -> Path:
        """Stage `auto`: calibration.json (read by ``--surface auto``) and fits.json."""
        return self.root / "artifacts" / "auto"

    @property
    def calibration_file(self) -> Path:
        return self.auto_dir / "calibration.json"

    @property
    def transfer_dir(self) -> Path:
        """artifacts/transfer/grasps.json: transferred grasps per row, object and method."""
        return self.root / "artifacts" / "transfer"

    @property
    def grasps_file(self) -> Path:
        return self.transfer_dir / "grasps.json"

    @property
    def precision_table(self) -> Path:
        """artifacts/precision/table2.md: Table 2 beside the paper's numbers."""
        return self.root / "artifacts" / "precision" / "table2.md"

    # -- stage align ---------------------------------------------------------------
    @property
    def align_dir(self) -> Path:
        """artifacts/align/: table1.md, results.json, meshes/<category>/<object>.obj."""
        return self.root / "artifacts" / "align"

    # -- stages evaluate, report ---------------------------------------------------
    @property
    def evaluate_dir(self) -> Path:
        """artifacts/evaluate/trials.json: every lift trial's outcome."""
        return self.root / "artifacts" / "evaluate"

    @property
    def trials_file(self) -> Path:
        return self.evaluate_dir / "trials.json"

    @property
    def report_dir(self) -> Path:
        """artifacts/report/: report.md and its PNG plots."""
        return self.root / "artifacts" / "report"

    @property
    def report_file(self) -> Path:
        return self.report_dir / REPORT_FILE

    # -- metrics and traces --------------------------------------------------------
    def metrics_file(self, stage: str) -> Path:
        return self.root / "metrics" / f"{stage}.json"

    @property
    def traces_dir(self) -> Path:
        return self.root / "artifacts" / "traces"

    def trace_file(self, stage: str) -> Path:
        return self.traces_dir / f"{stage}.rrd"


# -- data/meshes/index.json -----------------------------------------------------------
def write_index(meshes_dir: Path, entries: list[dict]) -> None:
    """Write ``<meshes_dir>/index.json`` (``meshes_dir``: stage prepare's output folder)."""
    io.write_json(Path(meshes_dir) / INDEX_FILE, {"objects": entries})


def read_index(ws: Workspace) -> list[dict]:
    """The object index written by `prepare` (name, family, split, seed, source, grasps,
    grasp_location: where the type's demonstrated grasp sits, config/schema.py GraspLocations)."""
    return io.read_json(ws.index_file)["objects"]


# -- expert grasps in data/meshes/<object>/meta.json -----------------------------------
def clean_number(value: float) -> float:
    """Round away float noise (1e-17, -0.0) so JSON output is stable and readable."""
    return round(float(value), 10) + 0.0


@dataclass
class GraspSpec:
    """An expert grasp in the object frame O.

    ``T_obj_grasp`` (4, 4) float64 maps gripper-frame points (G: +z approach, +y closing
    axis, origin midway between the pads) into O. ``opening_m`` is the finger gap in metres.
    ``rim_axes_xy`` ([[x, y], ...] in O, metres): a rim grasp's rim axes, the vertical lines
    about which the grasp may turn and stay on the rim, the grasp's own rim first (the
    headphones' two ear cups); None reads as the footprint centre's, [[0, 0]].
    """

    T_obj_grasp: np.ndarray
    opening_m: float
    rim_axes_xy: list[list[float]] | None = None

    def __post_init__(self) -> None:
        self.T_obj_grasp = np.asarray(self.T_obj_grasp, dtype=np.float64).reshape(4, 4)
        self.opening_m = float(self.opening_m)
        if self.rim_axes_xy is not None:
            axes = np.asarray(self.rim_axes_xy, dtype=np.float64)
            if axes.ndim != 2 or axes.shape[1] != 2 or len(axes) == 0 or not np.isfinite(axes).all():
                raise ValueError(
                    f"rim_axes_xy must be a list of finite [x, y] pairs, got {self.rim_axes_xy!r}"
                )
            self.rim_axes_xy = axes.tolist()

    def to_json(self) -> dict:
        """JSON-ready dict; the matrix as row-major nested lists."""
        out = {
            "T_obj_grasp": [[clean_number(v) for v in row] for row in self.T_obj_grasp],
            "opening_m": clean_number(self.opening_m),
        }
        if self.rim_axes_xy is not None:
            out["rim_axes_xy_m"] = [[clean_number(v) for v in xy] for xy in self.rim_axes_xy]
        return out

    @classmethod
    def from_json(cls, data: dict) -> GraspSpec:
        T = np.asarray(data["T_obj_grasp"], dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"T_obj_grasp must be 4x4, got shape {T.shape}")
        return cls(T_obj_grasp=T, opening_m=float(data["opening_m"]), rim_axes_xy=data.get("rim_axes_xy_m"))


def read_grasp(ws: Workspace, name: str, surface: str) -> GraspSpec:
    """The expert grasp of ``surface`` on object ``name`` (from its meta.json)."""
    meta = io.read_json(ws.meta_file(name))
    if surface not in meta["grasps"]:
        raise ValueError(f"{ws.meta_file(name)}: object has no '{surface}' grasp")
    return GraspSpec.from_json(meta["grasps"][surface])


# -- data/sdf/<object>.npz --------------------------------------------------------------
@dataclass(frozen=True)
class SdfSamples:
    """Samples in the mesh's own frame, metres; ``sdf`` is negative inside."""

    points: np.ndarray  # (N, 3) float32
    sdf: np.ndarray  # (N,) float32
    surface_points: np.ndarray  # (M, 3) float32
    surface_normals: np.ndarray  # (M, 3) float32, outward unit normals
    norm_center: np.ndarray  # (3,) float32: unit-sphere normalisation x' = (x - c) / s
    norm_scale: np.ndarray  # () float32: bounding radius s in metres

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


SDF_KEYS = ("points", "sdf", "surface_points", "surface_normals", "norm_center", "norm_scale")


def save_samples(path: Path, samples: SdfSamples) -> None:
    io.save_npz(path, samples.arrays())


def load_samples(ws: Workspace, name: str) -> SdfSamples:
    """Read data/sdf/<name>.npz back (no pickle), checking every array is there."""
    arrays = io.load_npz(ws.sdf_file(name), required=SDF_KEYS)
    return SdfSamples(**{key: arrays[key] for key in SDF_KEYS})


# -- artifacts/scans/<object>.npz -------------------------------------------------------
@dataclass
class Scan:
    """A merged object point cloud and the cameras that produced it."""

    points: np.ndarray
    """(N, 3) float32 object points in W (metres)."""
    K: np.ndarray
    """(V, 3, 3) intrinsics per view (pixels)."""
    T_W_Cam: np.ndarray
    """(V, 4, 4) extrinsics per view (Cam as in surfgrasp/sim/camera.py)."""
    image_size: tuple[int, int]
    """(width, height) in pixels."""
    T_W_O: np.ndarray
    """(4, 4) true object pose, for evaluation only (not an input of the method)."""


@dataclass
class ScanRecord:
    """A saved scan: the Scan plus its commanded yaw [rad]."""

    scan: Scan
    yaw: float


SCAN_KEYS = ("points", "K", "T_W_Cam", "image_size", "T_W_O", "yaw")


def object_seed(base_seed: int, name: str) -> int:
    """Per-object seed, stable when other objects are added or removed."""
    return int(np.random.SeedSequence([base_seed, zlib.crc32(name.encode())]).generate_state(1)[0])


def save_scan(path, rec: ScanRecord) -> None:
    s = rec.scan
    io.save_npz(
        path,
        {
            "points": s.points.astype(np.float32),
            "K": s.K,
            "T_W_Cam": s.T_W_Cam,
            "image_size": np.asarray(s.image_size, np.int64),
            "T_W_O": s.T_W_O,
            "yaw": np.float64(rec.yaw),
        },
    )


def load_scan(path) -> ScanRecord:
    d = io.load_npz(path, required=SCAN_KEYS)
    scan = Scan(d["points"], d["K"], d["T_W_Cam"], tuple(int(v) for v in d["image_size"]), d["T_W_O"])
    return ScanRecord(scan, float(np.asarray(d["yaw"]).reshape(-1)[0]))


# -- artifacts/models/<surface>/demo.json -----------------------------------------------
def read_demo(model_dir: Path) -> dict:
    """The demonstration of a trained model: surface, anchor, T_obj_demo, T_A_G, opening_m,
    metres_per_unit, sphere_radius_units, pre_aligned."""
    return io.read_json(Path(model_dir) / DEMO_FILE)


def write_demo(model_dir: Path, demo: dict) -> None:
    io.write_json(Path(model_dir) / DEMO_FILE, demo)


def write_training_grasps(model_dir: Path, rows: list[dict]) -> None:
    io.write_json(Path(model_dir) / TRAINING_GRASPS_FILE, {"objects": rows})


def read_training_grasps(model_dir: Path) -> list[dict]:
    return io.read_json(Path(model_dir) / TRAINING_GRASPS_FILE)["objects"]


# -- artifacts/transfer/grasps.json, artifacts/evaluate/trials.json ---------------------
def write_grasps(ws: Workspace, records: list[dict], choices: dict | None = None) -> None:
    """Every transferred grasp (README: format), with the val choices it was made with."""
    ws.transfer_dir.mkdir(parents=True, exist_ok=True)
    io.write_json(ws.grasps_file, {"format": GRASPS_FORMAT, "choices": choices, "grasps": records})


def read_grasps(ws: Workspace) -> list[dict]:
    return io.read_json(ws.grasps_file)["grasps"]


def write_trials(ws: Workspace, rows: list[dict]) -> None:
    io.write_json(ws.trials_file, {"trials": rows})
