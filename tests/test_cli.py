"""`surfgrasp transfer`: clear errors for unusable input, and the JSON of a successful run."""

import json

import numpy as np
import pytest
import torch

from surfgrasp import io
from surfgrasp.cli.app import main
from surfgrasp.models.config import ModelConfig
from surfgrasp.models.io import save_model
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.synthetic import surface_points

MPU = 0.07


@pytest.fixture
def models(tmp_path):
    """A tiny (untrained) handle model with a demonstration: enough to exercise the CLI."""
    d = tmp_path / "models" / "handle"
    save_model(d, LocalSurfaceModel(ModelConfig(code_dim=8, hidden=32), torch.Generator().manual_seed(0)))
    T = np.eye(4)
    T[:3, 3] = [0.05, 0.0, 0.04]
    io.write_json(
        d / "demo.json",
        {
            "surface": "handle",
            "anchor": "none",
            "T_obj_demo": T.tolist(),
            "T_A_G": np.eye(4).tolist(),
            "opening_m": 0.02,
            "metres_per_unit": MPU,
            "sphere_radius_units": 0.5,
            "pre_aligned": False,
        },
    )
    return tmp_path / "models"


@pytest.fixture
def cloud_file(tmp_path):
    pts = surface_points(500, np.random.default_rng(0), extent=0.9) * MPU + [0.05, 0.0, 0.04]
    path = tmp_path / "cloud.npy"
    np.save(path, pts)
    return path


@pytest.fixture
def lenient_project(tmp_path, monkeypatch, root):
    """A project (found through DVC_ROOT) whose params.yaml accepts any fit error."""
    from omegaconf import OmegaConf

    proj = tmp_path / "lenient"
    proj.mkdir()
    for marker in ("dvc.yaml", "pyproject.toml"):
        (proj / marker).write_text((root / marker).read_text())
    cfg = OmegaConf.load(root / "params.yaml")
    cfg.transfer.max_fit_error = 1e9
    (proj / "params.yaml").write_text(OmegaConf.to_yaml(cfg))
    monkeypatch.setenv("DVC_ROOT", str(proj))
    return proj


def max_fit_error():
    from surfgrasp.cli.common import project_config

    return project_config().transfer.max_fit_error


def run(capsys, *args):
    code = main(["transfer", "--steps", "5", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_success_prints_and_writes_the_grasp_json(capsys, models, cloud_file, tmp_path):
    out_file = tmp_path / "grasp.json"
    code, out, _ = run(
        capsys, "--cloud", cloud_file, "--surface", "handle", "--models", models, "--out", out_file
    )
    data = json.loads(out)
    # The model is untrained: its fit error is above the threshold, so the grasp is rejected (exit 1).
    assert data["fit_error"] > max_fit_error() and data["accepted"] is False and code == 1
    assert data == json.loads(out_file.read_text())
    assert set(data) >= {"T_world_grasp", "T_world_pregrasp", "opening_m", "fit_error", "surface", "time_s"}
    T, P = np.array(data["T_world_grasp"]), np.array(data["T_world_pregrasp"])
    assert T.shape == (4, 4) and np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-6)
    assert (
        np.allclose(P[:3, 2], T[:3, 2]) and np.linalg.norm(P[:3, 3] - T[:3, 3]) > 0.01
    )  # backed off along z


def test_accepted_grasp_exits_0(capsys, models, cloud_file, lenient_project):
    code, out, _ = run(capsys, "--cloud", cloud_file, "--surface", "handle", "--models", models)
    assert json.loads(out)["accepted"] is True and code == 0


def _npy(tmp_path, arr, name="c.npy"):
    path = tmp_path / name
    np.save(path, arr)
    return path


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda t: _npy(t, np.zeros((0, 3))), "empty"),
        (lambda t: _npy(t, np.full((50, 3), np.nan)), "NaN"),
        (lambda t: _npy(t, np.zeros((50, 2))), r"\(N, 3\)"),
        (lambda t: _npy(t, np.zeros((300, 3))), "exceed the limit"),
        (lambda t: t / "missing.ply", "no such file"),
        (
            lambda t: (t / "junk.ply").write_text("not a ply file at all") and t / "junk.ply",
            "not a readable PLY",
        ),
        (lambda t: (t / "x.npy").write_text("garbage") and t / "x.npy", "not a readable .npy"),
        (lambda t: (t / "c.xyz").write_text("1 2 3") and t / "c.xyz", "unsupported point-cloud format"),
    ],
)
def test_unusable_clouds_get_a_clear_error(capsys, models, tmp_path, make, message):
    path = make(tmp_path)
    code, out, err = run(
        capsys, "--cloud", path, "--surface", "handle", "--models", models, "--max-points", 200
    )
    assert code == 2 and out == ""
    assert pytest.importorskip("re").search(message, err), err


def test_missing_model_directory(capsys, cloud_file, tmp_path):
    code, _, err = run(capsys, "--cloud", cloud_file, "--models", tmp_path / "nowhere")
    assert code == 2 and "model directory not found" in err


def test_missing_surface_model(capsys, cloud_file, models):
    code, _, err = run(capsys, "--cloud", cloud_file, "--surface", "rim", "--models", models)
    assert code == 2 and "no trained surface model" in err


def test_unknown_surface(capsys, cloud_file, models):
    code, _, err = run(capsys, "--cloud", cloud_file, "--surface", "spout", "--models", models)
    assert code == 2 and "unknown surface 'spout'" in err


def test_auto_uses_the_models_that_exist(capsys, cloud_file, models):
    code, out, _ = run(capsys, "--cloud", cloud_file, "--surface", "auto", "--models", models)
    assert code == 1 and json.loads(out)["surface"] == "handle"  # untrained: rejected


def test_row_settings_and_surface(capsys, cloud_file, models, tmp_path):
    """--row takes a Table 3 row's surface and the settings chosen on val (the ring and
    transfer.fit without artifacts/tune/choices.json); an unknown row is named."""
    from surfgrasp import io
    from surfgrasp.cli.common import project_config, with_row
    from surfgrasp.transfer.choices import Choices

    project = project_config()
    root, tcfg = project.root, project.transfer
    rc, surface = with_row(tcfg, "headphones-rim", "auto")
    assert surface == "rim" and rc.candidates.pattern == "ring" and rc.fit == tcfg.fit
    (tmp_path / "artifacts/tune").mkdir(parents=True)
    io.write_json(
        tmp_path / "artifacts/tune/choices.json",
        Choices({"headphones-rim": "location"}, {"rim": {"sphere_radius": 0.25, "prune_keep": 6}}).to_json(),
    )
    (tmp_path / "params.yaml").write_text((root / "params.yaml").read_text())
    rc, _ = with_row(tcfg, "headphones-rim", "auto", tmp_path)
    assert rc.candidates.pattern == "radial" and (rc.fit.sphere_radius, rc.fit.prune_keep) == (0.25, 6)
    assert with_row(tcfg, "headphones-rim", "handle")[1] == "handle"
    assert with_row(tcfg, None, "auto") == (tcfg, "auto")
    code, _, err = run(capsys, "--cloud", cloud_file, "--row", "teapots-spout", "--models", models)
    assert code == 2 and "unknown row 'teapots-spout'" in err and "mugs-handle" in err
    code, _, err = run(capsys, "--cloud", cloud_file, "--row", "mugs-rim", "--models", models)
    assert code == 2 and "no trained surface model" in err  # the row's surface, rim, is not in `models`
    code, out, _ = run(capsys, "--cloud", cloud_file, "--row", "mugs-handle", "--models", models)
    assert code == 1 and json.loads(out)["surface"] == "handle"  # untrained: rejected


def test_library_output_on_descriptor_1_goes_to_stderr_and_stdout_holds_the_result():
    """The console command keeps stdout for its JSON: C libraries (Open3D, RPly, PyBullet)
    print their warnings on file descriptor 1, which the command points at stderr."""
    import subprocess
    import sys

    code = (
        "import os; from surfgrasp.cli.app import stdout_for_results_only; stdout_for_results_only(); "
        "os.write(1, b'[Open3D WARNING] from C\\n'); print('{\"ok\": 1}')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == '{"ok": 1}\n'
    assert "[Open3D WARNING] from C" in out.stderr
    import tomllib
    from pathlib import Path

    scripts = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["surfgrasp"] == "surfgrasp.cli.app:entry"
