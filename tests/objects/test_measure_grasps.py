"""tools/measure_grasps.py: the ray-cast measurements behind data/real/<name>.yaml."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import trimesh

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location("measure_grasps", ROOT / "tools" / "measure_grasps.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _box(extents, centre):
    b = trimesh.creation.box(extents=extents)
    b.apply_translation(centre)
    return b


def test_a_box_is_pinched_on_its_axis_at_40_percent_of_its_height(tool):
    g, note = tool.measure(_box((0.04, 0.04, 0.1), (0, 0, 0.05)), "cylinder")
    np.testing.assert_allclose(g["origin_m"], [0.0, 0.0, 0.04], atol=1e-4)
    assert g["approach"] == [1, 0, 0] and g["opening_m"] == pytest.approx(0.054, abs=1e-4)
    # a wide box: 3 cm behind the near face, and the opening capped at the Panda's 8 cm
    g, note = tool.measure(_box((0.12, 0.075, 0.1), (0, 0, 0.05)), "cylinder")
    assert g["origin_m"][0] == pytest.approx(-0.03, abs=1e-4)
    assert g["opening_m"] == tool.MAX_OPENING_M and "at most the Panda's" in note


def test_a_rim_is_pinched_across_its_wall_1_cm_below_the_top(tool):
    cup = trimesh.creation.annulus(r_min=0.03, r_max=0.032, height=0.08)
    cup.apply_translation((0, 0, 0.04))
    g, note = tool.measure(cup, "rim")
    np.testing.assert_allclose(g["origin_m"], [-0.031, 0.0, 0.07], atol=1e-4)
    assert g["approach"] == [0, 0, -1] and g["opening_m"] == pytest.approx(0.026, abs=2e-4)
    assert "2.0 mm wall" in note


def test_a_handle_bar_is_pinched_at_its_mid_height_across_its_width(tool):
    body = trimesh.creation.cylinder(radius=0.04, height=0.1)
    body.apply_translation((0, 0, 0.05))
    bar = _box((0.01, 0.012, 0.04), (0.06, 0.0, 0.05))
    g, _ = tool.measure(trimesh.util.concatenate([body, bar]), "handle")
    np.testing.assert_allclose(g["origin_m"], [0.06, 0.0, 0.05], atol=1e-4)
    assert g["approach"] == [-1, 0, 0] and g["opening_m"] == pytest.approx(0.026, abs=1e-4)
    # the handle at -45 deg: --find-yaw turns it back to +x
    turned = trimesh.util.concatenate([body, bar])
    turned.apply_transform(trimesh.transformations.rotation_matrix(np.deg2rad(-45), [0, 0, 1]))
    assert tool.find_yaw_deg(turned) == pytest.approx(45, abs=2)
