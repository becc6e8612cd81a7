"""Stage `prepare`: generate the procedural objects, import external meshes, index splits."""

from __future__ import annotations

import importlib.util
import logging
import re
import zlib
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from surfgrasp import io
from surfgrasp.artifacts import Workspace, write_index
from surfgrasp.config.compose import ConfigError
from surfgrasp.config.ranges import name_error
from surfgrasp.config.schema import ExternalSource, MeshPart, PrepareConfig
from surfgrasp.objects.annotations import check_annotations, read_annotations
from surfgrasp.objects.external import load_external
from surfgrasp.objects.import_config import ImportConfig
from surfgrasp.objects.io import write_object
from surfgrasp.objects.params import GraspParams
from surfgrasp.objects.registry import generate_object
from surfgrasp.objects.spec import ObjectModel
from surfgrasp.tracking.trace import TRACE_SPACING_M, Trace
from surfgrasp.transfer.pool import map_jobs

log = logging.getLogger(__name__)

SPLITS = ("train", "val", "test")
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb")
# "<package>:<path inside it>" (not a drive letter or a URL: the package is a Python name)
PACKAGE_SOURCE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*):(?!//)(.+)$")


@dataclass(frozen=True)
class ObjectEntry:
    """One row of data/meshes/index.json."""

    name: str
    family: str
    split: str
    seed: int
    source: str  # "procedural" or the external file's path
    group: str = ""  # an external source's group (rows of another group leave it out)


def object_seed(base_seed: int, family: str, split: str, index: int) -> int:
    """A seed per object from the config seed, stable under adding other families."""
    words = [base_seed, zlib.crc32(family.encode()), SPLITS.index(split), index]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def split_seed(cfg: PrepareConfig, split: str) -> int:
    """The seed stream of a split: test objects come from ``test_seed``, train and val from ``seed``.
    A different base seed and split word make the test stream independent of how many train
    or val objects there are; `procedural_entries` checks that no seed is shared."""
    return cfg.test_seed if split == "test" else cfg.seed


def procedural_entries(cfg: PrepareConfig) -> list[ObjectEntry]:
    entries = []
    for family, count in asdict(cfg.counts).items():
        for split in SPLITS:
            for i in range(count[split]):
                seed = object_seed(split_seed(cfg, split), family, split, i)
                entries.append(ObjectEntry(f"{family}_{split}_{i:03d}", family, split, seed, "procedural"))
    check_disjoint(entries)
    return entries


def check_disjoint(entries: list[ObjectEntry]) -> None:
    """Raise ValueError if two objects of a family share a seed (they would be the same
    geometry; across splits a test result would be a training result)."""
    seen: dict[tuple[str, int], str] = {}
    for e in entries:
        other = seen.setdefault((e.family, e.seed), e.name)
        if other != e.name:
            raise ValueError(
                f"prepare: objects {other} and {e.name} share seed {e.seed}; "
                "change data.prepare.seed or data.prepare.test_seed"
            )


def resolve_source(path: str, root: Path) -> Path:
    """The file or folder of a source path: relative to ``root``, absolute, or
    ``<package>:<path>`` inside an installed package (found without importing it)."""
    package = PACKAGE_SOURCE.match(path)
    if package:
        name, inside = package.groups()
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            raise FileNotFoundError(
                f"external mesh source {path!r}: package {name!r} is not installed "
                "(tools/setup.sh installs the asset packages of requirements-assets.txt)"
            )
        resolved = Path(next(iter(spec.submodule_search_locations))) / inside
    else:
        resolved = Path(path) if Path(path).is_absolute() else root / path
    if not resolved.exists():
        raise FileNotFoundError(f"external mesh source {path!r}: {resolved} does not exist")
    return resolved


def part_transform(part: MeshPart) -> np.ndarray:
    """(4, 4) placement of a part in its source's file frame."""
    for key in ("xyz", "rpy_deg"):
        v = list(getattr(part, key))
        if len(v) != 3 or not np.isfinite(np.asarray(v, dtype=np.float64)).all():
            raise ValueError(f"external mesh part {part.path!r}: {key} must be 3 finite numbers, got {v}")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", list(part.rpy_deg), degrees=True).as_matrix()
    T[:3, 3] = list(part.xyz)
    return T


def external_files(source: ExternalSource, root: Path) -> list[Path]:
    """The mesh files of a source: the file itself, or every mesh below a folder."""
    path = resolve_source(source.path, root)
    if path.is_file():
        return [path]
    shapenet = sorted(path.glob("*/models/model_normalized.obj")) + sorted(
        path.glob("*/*/models/model_normalized.obj")
    )
    if shapenet:
        return shapenet
    files = sorted(p for p in path.rglob("*") if p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise ValueError(f"external mesh source {source.path!r}: no {MESH_SUFFIXES} files in {path}")
    return files


def external_name(source: ExternalSource, file: Path, many: bool) -> str:
    """The object name of one file of a source; it becomes data/meshes/<name>/, so a file stem
    that is no plain name (config/ranges.py name_error) is refused, before any import work."""
    stem = file.parent.parent.name if file.name == "model_normalized.obj" else file.stem
    base = source.name or f"external_{stem}"
    name = f"{base}_{stem}" if many and source.name else base
    bad = name_error(f"external mesh source {source.path!r}: {file}: the object name", name)
    if bad:
        raise ValueError(bad)
    return name


def load_externals(
    sources: list[ExternalSource], root: Path, mesh_import: ImportConfig | None = None
) -> list[tuple[ObjectEntry, ObjectModel]]:
    loaded = []
    for source in sources:
        if source.split not in SPLITS:
            raise ValueError(
                f"external source {source.path!r}: split must be one of {SPLITS}, got {source.split!r}"
            )
        files = external_files(source, root)
        if (source.parts or source.grasps) and len(files) > 1:
            raise ValueError(
                f"external source {source.path!r}: parts and grasps belong to one object, "
                f"but the folder holds {len(files)} meshes"
            )
        parts = [(resolve_source(p.path, root), part_transform(p)) for p in source.parts]
        grasps = {}
        if source.grasps:
            grasps_file = resolve_source(source.grasps, root)
            grasps = read_annotations(grasps_file, GraspParams().max_opening_m)
        for file in files:
            name = external_name(source, file, many=len(files) > 1)
            obj = load_external(
                file,
                scale=source.scale,
                target_height_m=source.target_height_m,
                y_up=source.y_up,
                yaw_rad=float(np.deg2rad(source.yaw_deg)),
                name=name,
                cfg=mesh_import,
                parts=parts,
            )
            obj.family = source.family
            if grasps:
                check_annotations(obj.mesh, grasps, grasps_file)
                obj.grasps = dict(grasps)
            if obj.repairs:
                log.warning("%s: repaired (%s)", file, "; ".join(obj.repairs))
            entry = ObjectEntry(name, source.family, source.split, 0, str(source.path), source.group)
            loaded.append((entry, obj))
    return loaded


def trace_objects(trace: Trace, objs: list[tuple[ObjectEntry, ObjectModel]], per_family: int) -> None:
    """Lay out a few objects per family in a grid with their expert grasp frames."""
    rows: dict[str, int] = {}
    shown: Counter[str] = Counter()
    for entry, obj in objs:
        if shown[entry.family] >= per_family:
            continue
        row = rows.setdefault(entry.family, len(rows))
        T_W_O = np.eye(4)
        T_W_O[:2, 3] = shown[entry.family] * TRACE_SPACING_M, row * TRACE_SPACING_M
        shown[entry.family] += 1
        base = f"world/objects/{entry.name}"
        trace.pose(base, T_W_O, static=True)
        trace.mesh(f"{base}/mesh", obj.mesh.vertices, obj.mesh.faces)
        for surface, grasp in obj.grasps.items():
            trace.frame(f"{base}/grasps/{surface}", grasp.T_obj_grasp, static=True, label=surface)


def _no_state(root: Path) -> None:
    return None


def _make_object(state: None, job: tuple) -> ObjectModel:
    """Generate one procedural object and write its folder (in a worker)."""
    entry, families, out = job
    obj = generate_object(entry.family, entry.seed, families, name=entry.name)
    write_object(obj, out / entry.name)
    return obj


def prepare_objects(cfg: PrepareConfig, ws: Workspace, trace: Trace, progress: bool = True) -> dict:
    """Write data/meshes/<name>/ for every object and data/meshes/index.json.

    Everything is built in a temporary folder and swapped in at the end, so a failure
    leaves no partial data/meshes behind.
    """
    entries = procedural_entries(cfg)
    try:
        externals = load_externals(cfg.external, ws.root, cfg.mesh_import)
    except (ValueError, FileNotFoundError) as err:  # the stage prints it as one line, exit 2
        raise ConfigError(f"data.prepare.external: {err}") from err
    index, repairs, faces, written = [], 0, [], []
    with io.atomic_dir(ws.meshes_dir) as out:
        jobs = [(entry, cfg.families, out) for entry in entries]
        if cfg.processes > 1:
            log.info("prepare: %d procedural objects on %d processes", len(jobs), cfg.processes)
            objs = map_jobs(_make_object, jobs, _no_state, out, cfg.processes)
        else:
            objs = [
                _make_object(None, j) for j in tqdm(jobs, desc="prepare", unit="obj", disable=not progress)
            ]
        written += list(zip(entries, objs))
        for entry, obj in externals:
            write_object(obj, out / entry.name)
            repairs += len(obj.repairs)
            written.append((entry, obj))
        locations = asdict(cfg.grasp_locations)
        for entry, obj in written:
            index.append(
                {
                    **asdict(entry),
                    "grasps": sorted(obj.grasps),
                    "grasp_location": locations.get(entry.family, "ring"),
                }
            )
            faces.append(len(obj.mesh.faces))
        write_index(out, index)
    trace_objects(trace, written, cfg.trace_objects)
    counts: dict[str, dict[str, int]] = {}
    for entry in index:
        # a group's objects apart from the family's own: "real:mug"
        key = f"{entry['group']}:{entry['family']}" if entry["group"] else entry["family"]
        counts.setdefault(entry["split"], {}).setdefault(key, 0)
        counts[entry["split"]][key] += 1
    return {
        "objects": len(index),
        "objects_per_split": counts,
        "external_objects": len(externals),
        "repairs": repairs,
        # seconds, repairs and collision parts of each external mesh's import
        "imports": {
            e.name: {
                "seconds": o.import_report["times_s"]["total"],
                "repairs": o.repairs,
                "times_s": o.import_report["times_s"],
                "faces_in": o.import_report["faces_in"],
                "faces_out": o.import_report["faces_out"],
                "bodies_in": o.import_report["bodies_in"],
                "collision_parts": o.import_report["collision"]["parts"],
            }
            for e, o in externals
        },
        "faces_mean": float(np.mean(faces)) if faces else 0.0,
    }


def split_names(index: list[dict], split: str, families: list[str] | None = None) -> list[str]:
    """Names of one split's objects (of some families), in index order."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
    return [e["name"] for e in index if e["split"] == split and (families is None or e["family"] in families)]
