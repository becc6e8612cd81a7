"""Configuration of external mesh import: repair and convex decomposition (light: no
mesh library imports, so the config schema can reach it; values in conf/data/default.yaml)."""

from __future__ import annotations

from dataclasses import dataclass, field

from surfgrasp.config.ranges import at_least, fraction, positive

DECOMPOSITION_METHODS = ("vhacd", "coacd")


@dataclass
class RepairConfig:
    """How a raw mesh is made watertight (surfgrasp/objects/repair.py)."""

    max_faces: int = at_least(
        100, 20_000
    )  # decimate above this many faces: later steps scale with the face count
    min_body_fraction: float = fraction(
        0.01
    )  # disjoint solids below this fraction of the largest volume are dropped
    max_dropped_fraction: float = fraction(
        0.1
    )  # dropping more volume than this means several objects: rejected
    voxels_per_extent: int = at_least(
        8, 128
    )  # last-resort voxel remesh resolution along a body's largest side
    allow_remesh: bool = True  # False: a body MeshFix cannot close makes the mesh unrepairable


@dataclass
class DecompositionConfig:
    """Convex decomposition of imported meshes (surfgrasp/objects/collision.py).

    Chosen by benchmarks/import_mesh.py's measurement: time, part count, and whether a
    handle's hole and a cup's cavity stay free of collision material (docs/import.md).
    """

    method: str = "vhacd"  # "vhacd" (pybullet's V-HACD) or "coacd"
    max_parts: int = at_least(1, 32)  # at most this many hulls (the largest by volume are kept)
    vhacd_resolution: int = at_least(
        10_000, 200_000
    )  # V-HACD voxels; 50k-100k fill part of a mug's cavity and hole
    vhacd_concavity: float = positive(0.0025)  # V-HACD's max concavity (relative, after its normalisation)
    coacd_threshold: float = positive(0.05)  # CoACD's concavity threshold (relative to the bounding box)
    coacd_preprocess_resolution: int = at_least(10, 50)  # CoACD's manifold preprocessing voxel resolution


@dataclass
class ImportConfig:
    """How an external mesh becomes an object: its repair and its collision parts."""

    repair: RepairConfig = field(default_factory=RepairConfig)
    collision: DecompositionConfig = field(default_factory=DecompositionConfig)
