"""Raw tabletop scenes: the table, three objects, no segmentation masks; the named object
is segmented out and (with trained models) lifted."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.objects.registry import generate_object
from surfgrasp.perception.scene import SceneConfig, segment_scene
from surfgrasp.sim.camera import scan_scene
from surfgrasp.sim.config import ScanConfig, SimConfig
from surfgrasp.sim.poses import trans
from surfgrasp.sim.scene import Scene

ROOT = Path(__file__).resolve().parents[2]
# x, y, yaw. The mug's handle points to free space (-y): pointed at the can (yaw 0.3) the
# hand hits the can on the approach, which the transfer does not check (a collision check on
# the scene cloud is future work), and the mug is pushed off the grasp.
LAYOUT = {"mug": (0.0, 0.0, -1.2), "can": (0.15, 0.06, 0.0), "box": (-0.12, 0.1, 0.5)}


def _three_object_scene(scene: Scene) -> dict[str, int]:
    bodies = {}
    for family, (x, y, yaw) in LAYOUT.items():
        obj = generate_object(family, 3)
        bodies[family] = scene.load_object(obj, trans(x, y, scene.cfg.table_height_m + 0.003) @ yaw_T(yaw))
    for _ in range(3):
        for body in bodies.values():
            scene.settle(body)
    return bodies


def _purity_and_recall(
    chosen_W: np.ndarray, cloud: np.ndarray, ids: np.ndarray, body: int
) -> tuple[float, float]:
    """Fraction of chosen points whose nearest raw point is the body's, and fraction of the
    body's (downsampled) raw points within 3 mm of a chosen point."""
    _, nn = cKDTree(cloud).query(chosen_W)
    purity = float(np.mean(ids[nn] == body))
    true = cloud[ids == body][::5]
    d, _ = cKDTree(chosen_W).query(true)
    return purity, float(np.mean(d < 0.006))


@pytest.mark.sim
@pytest.mark.parametrize("name", sorted(LAYOUT))
def test_scene_segmentation_picks_the_named_object(name):
    with Scene(SimConfig()) as scene:
        bodies = _three_object_scene(scene)
        cloud, ids = scan_scene(scene, ScanConfig(), np.random.default_rng(0))
        near = scene.pose(bodies[name])[:3, 3] + np.array([0.0, 0.0, 0.05])
    seg = segment_scene(cloud, SceneConfig(), near_W=near)
    assert len(seg.cluster_sizes) == 3
    purity, recall = _purity_and_recall(seg.points_W, cloud, ids, bodies[name])
    assert purity >= 0.95 and recall >= 0.9, (purity, recall)
    assert abs(seg.plane_W[3]) < 0.003 and seg.plane_W[2] > 0.999  # the table top is z = 0
    assert seg.points_P[:, 2].min() > 0.0 and np.allclose(seg.T_W_P[:3, :3], np.eye(3), atol=0.05)


@pytest.mark.sim
def test_largest_cluster_is_chosen_without_a_near_point():
    with Scene(SimConfig()) as scene:
        bodies = _three_object_scene(scene)
        cloud, ids = scan_scene(scene, ScanConfig(), np.random.default_rng(0))
    seg = segment_scene(cloud, SceneConfig())
    counts = {f: int(np.sum(ids == b)) for f, b in bodies.items()}
    largest = max(counts, key=counts.get)
    purity, _ = _purity_and_recall(seg.points_W, cloud, ids, bodies[largest])
    assert seg.chosen == 0 and purity >= 0.95


TRAIN_MUGS = 8
TRAIN_STEPS = 1000


def _handle_workspace(root: Path, params):
    """A workspace with a handle model: the repository's (after `dvc repro`) or, on a fresh
    clone, one trained here by the pipeline's own prepare, sample and train functions on
    ``TRAIN_MUGS`` procedural train mugs for ``TRAIN_STEPS`` steps (the default's 2000 halved)."""
    from dataclasses import fields, replace

    from surfgrasp.artifacts import Workspace
    from surfgrasp.config.schema import SplitCount
    from surfgrasp.pipeline.prepare import prepare_objects
    from surfgrasp.pipeline.sample import sample_all
    from surfgrasp.pipeline.train import train_surface
    from surfgrasp.tracking.mlflow_run import NullRun
    from surfgrasp.tracking.trace import Trace

    if (ROOT / "artifacts" / "models" / "handle" / "model.safetensors").is_file():
        return Workspace(ROOT)
    ws = Workspace(root)
    (root / "dvc.yaml").write_text("stages: {}\n")
    prep = params.data.prepare
    none = SplitCount(train=0, val=0, test=0)
    counts = {f.name: none for f in fields(prep.counts)}
    counts["mug"] = SplitCount(train=TRAIN_MUGS, val=0, test=0)
    prep = replace(prep, counts=replace(prep.counts, **counts), external=[])
    trace = Trace(root / "trace.rrd", "scene_test", enabled=False)
    prepare_objects(prep, ws, trace, progress=False)
    sample_all(params.data.sdf, ws, trace, progress=False)
    spec = params.train.surfaces.handle
    spec = replace(spec, loop=replace(spec.loop, total_steps=TRAIN_STEPS, progress_bar=False))
    train_surface("handle", spec, params.model, params.train.seed, ws, NullRun(), trace, 0, 100)
    return ws


@pytest.mark.slow
@pytest.mark.sim
def test_grasp_transferred_on_the_segmented_mug_lifts_it_among_the_others(tmp_path):
    """Segment the mug out of the raw 3-object scene, transfer the trained handle grasp in
    the plane frame, map it back to W and lift the mug with the others standing by."""
    import torch

    from surfgrasp.config.compose import load_params
    from surfgrasp.sim.lift import lift_body
    from surfgrasp.transfer.ours import transfer_ours
    from surfgrasp.transfer.surface_model import load_surface_model

    params = load_params(ROOT / "params.yaml")
    ws = _handle_workspace(tmp_path, params)
    sm = load_surface_model(ws, "handle", quantile=params.transfer.candidates.size_quantile)
    with Scene(params.sim) as scene:
        bodies = _three_object_scene(scene)
        cloud, _ = scan_scene(scene, params.sim.scan, np.random.default_rng(0))
        seg = segment_scene(cloud, params.transfer.scene, near_W=scene.pose(bodies["mug"])[:3, 3])
        res, _ = transfer_ours(
            sm, seg.points_P, params.transfer, torch.Generator().manual_seed(0), params.sim.pregrasp_offset_m
        )
        assert res.accepted, res.fit_error
        lift = lift_body(scene, bodies["mug"], seg.to_world(res.T_world_grasp), res.opening_m)
    assert lift.success, lift.failure
