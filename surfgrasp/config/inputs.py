"""Typed limits on the files the command line reads (group `inputs`, conf/inputs/).

A light module (no torch, trimesh or PyBullet): the CLI checks its inputs against these
before any heavy module (mesh repair, V-HACD, PyBullet, torch) sees them.
"""

from __future__ import annotations

from dataclasses import dataclass

from surfgrasp.config.ranges import at_least, positive


@dataclass
class InputLimits:
    """Refusal limits of `surfgrasp transfer`, `lift` and `try` (exit status 2 above them)."""

    # Meshes with more faces are refused, not decimated: repair and V-HACD time and memory
    # grow with the face count (a 2.4M-face mesh took 4 minutes and 17 GB).
    max_mesh_faces: int = at_least(4, 300_000)  # a tetrahedron has 4
    # Largest side of a mesh (after --scale) or a cloud, metres. Outside this range the file
    # is most likely in other units (a mug in millimetres is 100 m tall) or not one object;
    # the scanning cameras stand 0.45 m from the table centre.
    # Pixels of a --depth image, read from its header before any pixel is decoded: a small
    # PNG can declare 6000 x 6000 pixels (4.6 GB and two minutes to turn into points). A
    # 1920 x 1080 sensor has 2.1 M.
    max_depth_pixels: int = at_least(1, 4_194_304)
    min_object_size_m: float = positive(0.02)
    max_object_size_m: float = positive(0.8)  # and > min_object_size_m (checked at compose time)

    def config_errors(self) -> list[str]:
        """Relations between the fields (config/ranges.py range_errors reports them)."""
        if self.min_object_size_m >= self.max_object_size_m:
            lo, hi = self.min_object_size_m, self.max_object_size_m
            return [f"min_object_size_m = {lo!r}: must be below max_object_size_m = {hi!r}"]
        return []
