"""Data classes shared by the object generators, loaders and writers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import trimesh


@dataclass
class GraspSpec:
    """An expert grasp in the object frame O.

    ``T_obj_grasp`` (4, 4) float64 maps gripper-frame points (G: +z approach, +y closing
    axis, origin midway between the pads) into O. ``opening_m`` is the finger gap in metres.
    """

    T_obj_grasp: np.ndarray
    opening_m: float

    def __post_init__(self) -> None:
        self.T_obj_grasp = np.asarray(self.T_obj_grasp, dtype=np.float64).reshape(4, 4)
        self.opening_m = float(self.opening_m)

    def to_json(self) -> dict:
        """JSON-ready dict; the matrix as row-major nested lists."""
        return {"T_obj_grasp": [[_clean(v) for v in row] for row in self.T_obj_grasp],
                "opening_m": _clean(self.opening_m)}

    @classmethod
    def from_json(cls, data: dict) -> "GraspSpec":
        T = np.asarray(data["T_obj_grasp"], dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"T_obj_grasp must be 4x4, got shape {T.shape}")
        return cls(T_obj_grasp=T, opening_m=float(data["opening_m"]))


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


def _clean(value: float) -> float:
    """Round away float noise (1e-17, -0.0) so JSON output is stable and readable."""
    return round(float(value), 10) + 0.0
