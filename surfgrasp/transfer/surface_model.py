"""A trained surface model with its demonstration, ready for transfer."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from surfgrasp import io
from surfgrasp.models.io import load_model
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.transfer.cloud import CloudFeatures, cloud_features

SURFACES = ("handle", "rim", "cylinder")
ANCHOR_SURFACE_SAMPLES = 20000  # area-weighted anchor surface points for its features


class ModelMissingError(FileNotFoundError):
    """A surface model directory is missing or incomplete."""


@dataclass
class SurfaceModel:
    """Frozen network plus the demonstration: ``T_O_D`` is the anchor's demonstrated grasp in
    its object frame O (A = D, so ``T_A_G`` is the identity for models of stage train)."""

    surface: str
    net: LocalSurfaceModel
    anchor: str
    T_O_D: np.ndarray  # (4, 4) metres
    T_A_G: np.ndarray  # (4, 4) metres
    opening_m: float
    metres_per_unit: float
    anchor_features: CloudFeatures | None  # of the anchor in its frame O; None: unknown
    anchor_points: np.ndarray | None  # (n, 3) anchor surface points in O (candidate placement)


def load_surface_model(directory: Path, anchor_mesh: Path | None = None, device: str = "cpu",
                       quantile: float = 0.95) -> SurfaceModel:
    """Load ``artifacts/models/<surface>``; ``anchor_mesh`` (the anchor's mesh.obj, optional)
    gives the anchor's size and surface, used to scale and place candidates."""
    directory = Path(directory)
    for name in ("model.safetensors", "config.json", "demo.json"):
        if not (directory / name).is_file():
            raise ModelMissingError(f"{directory}: no trained surface model ({name} missing); "
                                    "train it with `python stages/train.py <surface>`")
    demo = io.read_json(directory / "demo.json")
    feats, pts = None, None
    if anchor_mesh is not None and Path(anchor_mesh).is_file():
        import trimesh

        mesh = trimesh.load(anchor_mesh, force="mesh", process=False)
        pts = np.asarray(trimesh.sample.sample_surface(mesh, ANCHOR_SURFACE_SAMPLES, seed=0)[0])
        feats = cloud_features(pts, quantile)
    return SurfaceModel(demo["surface"], load_model(directory, device).eval(), demo["anchor"],
                        np.asarray(demo["T_obj_demo"], float), np.asarray(demo["T_A_G"], float),
                        float(demo["opening_m"]), float(demo["metres_per_unit"]), feats, pts)
