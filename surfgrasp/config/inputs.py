"""Typed limits on the files the command line reads (group `inputs`, conf/inputs/).

No imports beyond the standard library: the CLI checks its inputs against these before any
heavy module (trimesh repair, V-HACD, PyBullet, torch) sees them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class InputLimits:
    """Refusal limits of `surfgrasp transfer`, `lift` and `try` (exit status 2 above them)."""

    # Meshes with more faces are refused, not decimated: repair and V-HACD time and memory
    # grow with the face count (a 2.4M-face mesh took 4 minutes and 17 GB).
    max_mesh_faces: int = 300_000
    # Largest side of a mesh (after --scale) or a cloud, metres. Outside this range the file
    # is most likely in other units (a mug in millimetres is 100 m tall) or not one object;
    # the scanning cameras stand 0.45 m from the table centre.
    min_object_size_m: float = 0.02
    max_object_size_m: float = 0.8
