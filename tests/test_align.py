"""Stage `align` (Table 1): Chamfer and marching cubes on known answers, alignment of a
known-perturbed synthetic set, and the library run end to end on the smoke config."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from surfgrasp.eval.alignment import reconstruct_shape, shape_scores, summarise_repeats
from surfgrasp.eval.chamfer import chamfer_meshes, chamfer_points
from surfgrasp.eval.reconstruct import marching_cubes_mesh
from surfgrasp.pipeline.align import pose_errors, random_perturbations
from surfgrasp.training.config import LossWeights
from surfgrasp.training.synthetic import handle_sdf
from tests.synthetic_model import train_synthetic


def _grid(spacing: float = 1.0, n: int = 6) -> np.ndarray:
    axis = np.arange(n) * spacing
    return np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)


def test_chamfer_of_identical_sets_is_zero():
    pts = np.random.default_rng(0).normal(size=(500, 3))
    assert chamfer_points(pts, pts) == 0.0


@pytest.mark.parametrize("shift", [0.05, 0.2, 0.4])
def test_chamfer_of_a_shifted_grid_is_twice_the_squared_shift(shift):
    # A shift below half the grid spacing keeps every nearest neighbour the shifted twin.
    a = _grid()
    assert chamfer_points(a, a + [shift, 0.0, 0.0]) == pytest.approx(2 * shift**2, rel=1e-9)


def test_chamfer_rejects_bad_shapes():
    with pytest.raises(ValueError, match="non-empty"):
        chamfer_points(np.zeros((0, 3)), np.zeros((4, 3)))


@pytest.mark.parametrize("radius", [0.3, 0.6])
def test_marching_cubes_of_a_sphere_sdf_is_that_sphere(radius):
    mesh = marching_cubes_mesh(lambda p: np.linalg.norm(p, axis=1) - radius, 1.0, 48)
    r = np.linalg.norm(mesh.vertices, axis=1)
    assert abs(r.mean() - radius) < 0.01 and r.std() < 0.01
    assert mesh.volume == pytest.approx(4 / 3 * np.pi * radius**3, rel=0.03)  # positive: normals outward


def test_marching_cubes_without_a_sign_change_is_empty():
    assert len(marching_cubes_mesh(lambda p: np.ones(len(p)), 1.0, 8).faces) == 0


def test_random_perturbations_respect_the_maxima():
    T = random_perturbations(50, np.deg2rad(30.0), 0.2, np.random.default_rng(0))
    err = pose_errors(np.tile(np.eye(4), (50, 1, 1)), T)
    assert np.allclose(T[0], np.eye(4))
    assert err[1:, 0].max() <= 30.0 + 1e-9 and err[1:, 1].max() <= 0.2 + 1e-9 and err[1:, 0].min() > 0


def test_pose_errors_vanish_for_the_true_inverse():
    T = random_perturbations(5, 0.5, 0.2, np.random.default_rng(1))
    assert np.allclose(pose_errors(np.linalg.inv(T), T), 0.0, atol=1e-6)


def test_summary_is_over_repetition_means_without_the_anchor():
    def row(c):
        return {
            "recon_chamfer": c,
            "perturbed_chamfer": 10.0,
            "rot_err_deg": 1.0,
            "trans_err": 0.0,
            "tilt_err_deg": 0.0,
        }

    out = summarise_repeats([[row(99.0), row(1.0), row(3.0)], [row(99.0), row(4.0), row(6.0)]])
    assert out["recon_chamfer_mean"] == pytest.approx(3.5) and out["recon_chamfer_std"] == pytest.approx(1.5)
    assert out["perturbed_chamfer_std"] == 0.0 and out["recon_failures"] == 0


@pytest.fixture(scope="module")
def aligned_synthetic():
    """The analytic handle under 4 known perturbations (anchor unperturbed), trained briefly."""
    model, res, T = train_synthetic(
        np.deg2rad(20.0),
        0.05,
        rng_seed=2,
        total_steps=500,
        sphere_radius=0.8,
        lr_codes=1e-4,
        lr_pose=1e-2,
        loss=LossWeights(clamp_delta=0.1),
    )
    return model, res, T


@pytest.mark.slow
def test_alignment_undoes_known_perturbations(aligned_synthetic):
    _, res, T = aligned_synthetic
    err = pose_errors(res.H.double().numpy(), T)
    start = pose_errors(np.tile(np.eye(4), (4, 1, 1)), T)
    # Adam's steps at lr 1e-2 leave a jitter of about a degree: compare with the start.
    assert np.all(err[1:, 0] < 3.0) and err[1:, 0].mean() < 0.3 * start[1:, 0].mean(), (err, start)
    assert np.all(err[1:, 1] < 0.03), err


@pytest.mark.slow
def test_reconstruction_is_far_closer_than_the_perturbed_truth(aligned_synthetic):
    import trimesh

    model, res, T = aligned_synthetic
    # Samples span a cube of half-size 0.8: compare both inside a smaller sphere (r = 0.7).
    r = 0.7
    truth = marching_cubes_mesh(lambda x: np.maximum(handle_sdf(x), np.linalg.norm(x, axis=1) - r), r, 48)
    ratios = []
    for i in range(1, 4):
        recon = reconstruct_shape(model, res.shape_codes[i], r, r, 48)
        s = shape_scores(recon, trimesh.Trimesh(truth.vertices, truth.faces), T[i], 3000, seed=i)
        ratios.append(s["recon_chamfer"] / s["perturbed_chamfer"])
    assert np.mean(ratios) < 0.2, ratios
    assert chamfer_meshes(truth, truth, 3000, 0) < 1e-3  # sampling floor of the score itself


@pytest.mark.slow
def test_align_runs_on_the_smoke_config(tmp_path: Path):
    """prepare + sample + align as library calls on a tmp workspace with the smoke config."""
    from dataclasses import replace

    from surfgrasp import io
    from surfgrasp.artifacts import Workspace
    from surfgrasp.config.compose import compose_config, validate
    from surfgrasp.pipeline.align import run_align
    from surfgrasp.pipeline.prepare import prepare_objects
    from surfgrasp.pipeline.sample import sample_all
    from surfgrasp.tracking.mlflow_run import NullRun
    from surfgrasp.tracking.trace import Trace, read_entities

    root = Path(__file__).resolve().parents[1]
    cfg = validate(compose_config(["experiment=smoke"], root / "conf"), "smoke")
    # The smoke config imports two of the real set, whose annotations are workspace files.
    shutil.copytree(root / "data" / "real", tmp_path / "data" / "real")
    ws = Workspace(tmp_path)
    with Trace(tmp_path / "data.rrd", "test", False) as trace:
        prepare_objects(cfg.data.prepare, ws, trace)
        sample_all(cfg.data.sdf, ws, trace, progress=False)
    with Trace(tmp_path / "align.rrd", "test", True) as trace:
        metrics = run_align(cfg.align, cfg.model, ws, NullRun(), trace)
    for category in cfg.align.categories:
        m = metrics[category]
        assert m["repeats"] == cfg.align.repeats and m["perturbed_chamfer_mean"] > 0
        assert {"recon_chamfer_std", "pose_rot_err_mean_deg", "train_wall_s"} <= set(m)
    out = ws.align_dir
    assert "| paper | mugs | 1.5 | 17.5 |" in (out / "table1.md").read_text()
    results = io.read_json(out / "results.json")["categories"]
    assert len(results[cfg.align.categories[0]]) == cfg.align.repeats
    entities = read_entities(tmp_path / "align.rrd")
    assert any("/perturbed/" in e for e in entities) and any("/aligned/" in e for e in entities)

    # On 2 worker processes: the same results, and the workers' MLflow calls reach the run.
    logged: list[list[str]] = []

    class Run(NullRun):
        def log_metrics(self, metrics, step=0):
            logged.append(sorted(metrics))

    with Trace(tmp_path / "align2.rrd", "test", True) as trace:
        run_align(replace(cfg.align, processes=2), cfg.model, ws, Run(), trace)
    assert io.read_json(out / "results.json")["categories"] == results
    assert any(any(k.endswith("/recon_chamfer_mean") for k in keys) for keys in logged)
    assert read_entities(tmp_path / "align2.rrd") == entities
