"""Configuration of raw scene segmentation (light: no Open3D import, so the config schema
can reach it; values in conf/transfer/default.yaml, ``scene``)."""

from __future__ import annotations

from dataclasses import dataclass

from surfgrasp.config.ranges import at_least, nonneg, positive, ranged


@dataclass
class SceneConfig:
    """Table plane removal, clustering and the object's base (surfgrasp/perception/scene.py)."""

    voxel_m: float = nonneg(0.003)  # downsample first: RANSAC and DBSCAN cost grows with the points
    plane_distance_m: float = positive(0.004)  # RANSAC inlier band: depth noise of a tabletop sensor
    plane_iterations: int = at_least(
        1, 500
    )  # RANSAC trials; the table is most of the points, so few are needed
    max_tilt_deg: float = ranged(30.0, ge=0, le=90)  # the table normal is within this of +z (z roughly up)
    min_height_m: float = nonneg(
        0.006
    )  # clustering uses only points higher above the plane (clear of the table)
    base_height_m: float = nonneg(
        0.002
    )  # lower points down to this height join the object they touch (its base)
    cluster_eps_m: float = positive(
        0.012
    )  # DBSCAN radius: above the point spacing, below the gap between objects
    cluster_min_points: int = at_least(1, 10)  # DBSCAN core-point neighbourhood
    min_object_points: int = at_least(10, 50)  # smaller clusters are noise, not objects
    seed: int = nonneg(0)  # Open3D's RANSAC sampling
