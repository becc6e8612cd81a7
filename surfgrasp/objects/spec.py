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
    ``repairs`` lists every repair applied to the mesh (empty for generated objects).
    """

    name: str
    family: str
    seed: int
    mesh: trimesh.Trimesh
    collision_parts: list[trimesh.Trimesh]
    grasps: dict[str, GraspSpec]
    size: dict[str, float]
    repairs: list[str] = field(default_factory=list)


class FamilyBuild(NamedTuple):
    """What one family generator returns (before naming and validation)."""

    mesh: trimesh.Trimesh
    collision_parts: list[trimesh.Trimesh]
    grasps: dict[str, GraspSpec]
    size: dict[str, float]
