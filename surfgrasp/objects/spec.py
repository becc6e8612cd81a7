"""Data classes shared by the object generators, loaders and writers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import trimesh

from surfgrasp.artifacts import GraspSpec


@dataclass
class ObjectModel:
    """A mesh in the canonical frame O with collision parts and expert grasps.

    ``seed`` is -1 for external meshes. ``size`` holds metric dimensions (keys end in _m).
    ``repairs`` lists every repair applied to the mesh (empty for generated objects);
    ``import_report`` (external meshes) adds the seconds per import step, face and body
    counts and the collision decomposition (surfgrasp/objects/repair.py ImportReport).
    """

    name: str
    family: str
    seed: int
    mesh: trimesh.Trimesh
    collision_parts: list[trimesh.Trimesh]
    grasps: dict[str, GraspSpec]
    size: dict[str, float]
    repairs: list[str] = field(default_factory=list)
    import_report: dict = field(default_factory=dict)


class FamilyBuild(NamedTuple):
    """What one family generator returns (before naming and validation)."""

    mesh: trimesh.Trimesh
    collision_parts: list[trimesh.Trimesh]
    grasps: dict[str, GraspSpec]
    size: dict[str, float]
