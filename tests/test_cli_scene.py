"""`surfgrasp transfer --scene / --depth`: the object is segmented from a raw tabletop
cloud, fitted in the table frame and reported in the world; bad scene inputs exit 2."""

import json

import numpy as np

from surfgrasp.cli.app import main
from surfgrasp.training.synthetic import surface_points
from tests.test_cli import MPU, models  # noqa: F401  (fixture)


def _scene(tmp_path, with_object=True):
    rng = np.random.default_rng(0)
    table = np.column_stack([rng.uniform(-0.3, 0.3, (8000, 2)), np.zeros(8000)]) + [0, 0, 0.75]
    parts = [table]
    if with_object:
        obj = surface_points(1500, rng, extent=0.9) * MPU
        obj[:, 2] -= obj[:, 2].min() - 0.002
        parts.append(obj + [0.1, 0.05, 0.75])
    path = tmp_path / ("scene.npy" if with_object else "table.npy")
    np.save(path, np.vstack(parts))
    return path


def run(capsys, *args):
    code = main(["transfer", "--steps", "3", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_scene_object_is_fitted_in_the_table_frame_and_reported_in_the_world(capsys, models, tmp_path):  # noqa: F811
    code, out, _ = run(
        capsys,
        "--scene",
        _scene(tmp_path),
        "--surface",
        "handle",
        "--models",
        models,
        "--near",
        "0.1,0.05,0.8",
    )
    data = json.loads(out)
    assert code in (0, 1) and data["scene"]["clusters"] and data["scene"]["chosen"] == 0
    assert abs(data["scene"]["plane_height_m"] - 0.75) < 0.003 and data["scene"]["plane_tilt_deg"] < 1.0
    T = np.array(data["T_world_grasp"])
    assert T[2, 3] > 0.74  # in the world, where the table is at z = 0.75, not in the table frame


def test_bad_scene_inputs_exit_2_with_one_line(capsys, models, tmp_path):  # noqa: F811
    cases = [
        (("--scene", _scene(tmp_path, with_object=False)), "above the table plane"),
        (("--depth", tmp_path / "d.png"), "needs --intrinsics"),
        (("--cloud", _scene(tmp_path), "--near", "0,0,0"), "--near applies to --scene and --depth"),
        (("--scene", _scene(tmp_path), "--near", "1,2"), "three numbers"),
        (("--scene", _scene(tmp_path), "--intrinsics", tmp_path / "K.json"), "apply to --depth only"),
    ]
    for args, message in cases:
        code, _, err = run(capsys, *args, "--surface", "handle", "--models", models)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, (args, err)


def test_a_depth_image_over_the_pixel_limit_is_refused_from_its_header(capsys, models, tmp_path):  # noqa: F811
    """A small PNG can declare millions of pixels: its size is read from the header and checked
    against inputs.max_depth_pixels before a pixel is decoded."""
    from PIL import Image

    from surfgrasp.config.inputs import InputLimits

    big = tmp_path / "big.png"
    Image.new("I;16", (2100, 2100)).save(big)  # 4.4 M pixels of zeros: a few KB on disk
    assert big.stat().st_size < 100_000 and 2100 * 2100 > InputLimits().max_depth_pixels
    (tmp_path / "K.json").write_text(json.dumps({"fx": 500, "fy": 500, "cx": 1050, "cy": 1050}))
    code, _, err = run(
        capsys, "--depth", big, "--intrinsics", tmp_path / "K.json", "--surface", "handle", "--models", models
    )
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "big.png: the depth image is 2100 x 2100 = 4,410,000 pixels, above the limit of 4,194,304" in err
