"""`surfgrasp lift` and `surfgrasp try`: results on a known object, clear errors otherwise."""

import json

import numpy as np
import pytest

from surfgrasp.cli.app import main
from surfgrasp.objects.registry import generate_object


@pytest.fixture
def mug(tmp_path):
    obj = generate_object("mug", 3)
    path = tmp_path / "mug.obj"
    obj.mesh.export(path)
    return path, obj.grasps["handle"]


def write_grasp(path, T, opening):
    path.write_text(json.dumps({"T_world_grasp": np.asarray(T).tolist(), "opening_m": opening}))
    return path


@pytest.mark.sim
def test_lift_of_the_expert_handle_grasp_succeeds_and_a_grasp_beside_fails(mug, tmp_path, capsys):
    path, grasp = mug
    good = write_grasp(tmp_path / "good.json", grasp.T_obj_grasp, grasp.opening_m)
    assert main(["lift", "--mesh", str(path), "--grasp", str(good)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is True and out["post_grasp_motion_cm"] < 0.7
    beside = grasp.T_obj_grasp.copy()
    beside[:3, 3] += [0.0, 0.1, 0.0]
    bad = write_grasp(tmp_path / "bad.json", beside, grasp.opening_m)
    assert main(["lift", "--mesh", str(path), "--grasp", str(bad)]) == 1  # exit status 1: a failed lift
    assert json.loads(capsys.readouterr().out)["success"] is False


def test_lift_errors_name_the_culprit(mug, tmp_path, capsys):
    path, grasp = mug
    good = write_grasp(tmp_path / "good.json", grasp.T_obj_grasp, grasp.opening_m)
    assert main(["lift", "--mesh", str(tmp_path / "missing.obj"), "--grasp", str(good)]) == 2
    assert "missing.obj" in capsys.readouterr().err
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    assert main(["lift", "--mesh", str(path), "--grasp", str(broken)]) == 2
    assert "broken.json" in capsys.readouterr().err
    wrong = write_grasp(tmp_path / "wrong.json", np.eye(3), 0.03)
    assert main(["lift", "--mesh", str(path), "--grasp", str(wrong)]) == 2
    assert "4x4" in capsys.readouterr().err


def test_try_without_models_is_a_clear_error(mug, tmp_path, capsys):
    path, _ = mug
    assert main(["try", "--mesh", str(path), "--models", str(tmp_path / "nomodels")]) == 2
    assert "nomodels" in capsys.readouterr().err
    assert main(["try", "--mesh", str(path), "--surface", "spout"]) == 2
    assert "unknown surface 'spout'" in capsys.readouterr().err


@pytest.mark.sim
@pytest.mark.slow
def test_try_runs_scan_transfer_and_lift_and_exits_1_for_a_rejected_grasp(mug, tmp_path, capsys):
    """An untrained model's fit is rejected (exit 1) but the whole run still prints its JSON
    and writes the trace."""
    import torch

    from surfgrasp import io
    from surfgrasp.models.config import ModelConfig
    from surfgrasp.models.io import save_model
    from surfgrasp.models.local_surface import LocalSurfaceModel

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
            "metres_per_unit": 0.07,
            "sphere_radius_units": 0.5,
            "pre_aligned": False,
        },
    )
    path, _ = mug
    trace = tmp_path / "try.rrd"
    code = main(
        [
            "try",
            "--mesh",
            str(path),
            "--models",
            str(tmp_path / "models"),
            "--steps",
            "3",
            "--yaw",
            "30",
            "--trace",
            str(trace),
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert out["surface"] == "handle" and out["accepted"] is False and code == 1
    assert set(out) >= {"success", "post_grasp_motion_cm", "failure", "time_s", "T_world_grasp", "opening_m"}
    assert trace.is_file() and trace.stat().st_size > 0
