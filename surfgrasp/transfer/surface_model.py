"""A trained surface model with its demonstration, ready for transfer."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from surfgrasp.artifacts import DEMO_FILE, MODEL_CONFIG_FILE, MODEL_FILE, Workspace, read_demo
from surfgrasp.models.io import ModelFileError, load_model
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.transfer.cloud import CloudFeatures, cloud_features

ANCHOR_SURFACE_SAMPLES = 20000  # area-weighted anchor surface points for its features
DEMO_FIELDS = ("surface", "anchor", "T_obj_demo", "T_A_G", "opening_m", "metres_per_unit")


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


def checked_demo(directory: Path) -> dict:
    """demo.json of a model directory, checked: ModelFileError names the file and the field.
    The anchor must be a plain object name (it is joined into a path under data/meshes)."""
    path = Path(directory) / DEMO_FILE
    try:
        demo = read_demo(directory)
    except (ValueError, UnicodeDecodeError) as err:  # io.read_json names the file already
        raise ModelFileError(
            str(err) if str(path) in str(err) else f"{path}: not valid JSON ({err})"
        ) from err
    if not isinstance(demo, dict):
        raise ModelFileError(f"{path}: expected a JSON object, got {type(demo).__name__}")
    missing = [k for k in DEMO_FIELDS if k not in demo]
    if missing:
        raise ModelFileError(f"{path}: missing field(s) {', '.join(missing)}")
    for key in ("T_obj_demo", "T_A_G"):
        try:
            T = np.asarray(demo[key], dtype=float)
        except (TypeError, ValueError):
            T = np.empty(0)
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise ModelFileError(f"{path}: '{key}' must be a finite 4x4 matrix")
    for key in ("opening_m", "metres_per_unit"):
        value = demo[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < float("inf"):
            raise ModelFileError(f"{path}: '{key}' must be a finite number > 0, got {value!r}")
    for key in ("surface", "anchor"):
        if not isinstance(demo[key], str):
            raise ModelFileError(f"{path}: '{key}' must be a string, got {demo[key]!r}")
    if Path(demo["anchor"]).name != demo["anchor"]:
        raise ModelFileError(f"{path}: 'anchor' must be an object name, got {demo['anchor']!r}")
    return demo


def load_surface_model(
    ws: Workspace | None,
    surface: str,
    device: str = "cpu",
    quantile: float = 0.95,
    models_dir: Path | None = None,
) -> SurfaceModel:
    """Load the trained model of ``surface`` from ``models_dir`` (default: the workspace's
    artifacts/models) with its anchor's surface points and size, read from the anchor's
    mesh in the workspace (used to scale and place candidates;
    unknown, None, without a workspace or when the mesh is absent). ModelMissingError for a
    missing file, ModelFileError (naming the file) for one that exists but cannot be used."""
    if models_dir is None:
        if ws is None:
            raise ValueError("load_surface_model needs a workspace or a models_dir")
        models_dir = ws.models_dir
    directory = Path(models_dir) / surface
    for name in (MODEL_FILE, MODEL_CONFIG_FILE, DEMO_FILE):
        if not (directory / name).is_file():
            raise ModelMissingError(
                f"{directory}: no trained surface model ({name} missing); "
                "train it with `python stages/train.py <surface>`"
            )
    demo = checked_demo(directory)
    feats, pts = None, None
    anchor_mesh = ws.mesh_file(demo["anchor"]) if ws is not None else None
    if anchor_mesh is not None and anchor_mesh.is_file():
        import trimesh

        mesh = trimesh.load(anchor_mesh, force="mesh", process=False)
        pts = np.asarray(trimesh.sample.sample_surface(mesh, ANCHOR_SURFACE_SAMPLES, seed=0)[0])
        feats = cloud_features(pts, quantile)
    return SurfaceModel(
        demo["surface"],
        load_model(directory, device).eval(),
        demo["anchor"],
        np.asarray(demo["T_obj_demo"], float),
        np.asarray(demo["T_A_G"], float),
        float(demo["opening_m"]),
        float(demo["metres_per_unit"]),
        feats,
        pts,
    )
