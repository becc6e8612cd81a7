"""Candidate patterns (ring / radial / side / top) on synthetic clouds: where the candidates start."""

import numpy as np
import pytest

from surfgrasp import io
from surfgrasp.geometry.transforms import transform_points, yaw_T
from surfgrasp.training.config import ScalePrior
from surfgrasp.transfer.candidates import (
    approach_direction,
    candidate_frames,
    demo_depth,
    minimal_rotation,
    ring_candidates,
    top_point,
)
from surfgrasp.transfer.choices import (
    Choices,
    ChoicesError,
    chosen_config,
    read_choices,
    ring_config,
    surface_config,
)
from surfgrasp.transfer.cloud import cloud_features
from surfgrasp.transfer.config import CandidateConfig, Select, TransferConfig

# The mug-handle demo of conf (artifacts/models/handle/demo.json): the hand approaches along
# -x of O onto a vertical bar 7.6 cm out, closing along y.
HANDLE_DEMO = np.array([[0.0, 0, -1, 0.076], [0, 1, 0, 0], [1, 0, 0, 0.046], [0, 0, 0, 1]])
BAR_HALF_THICKNESS = 0.005


def handle_anchor(rng) -> np.ndarray:
    """Points of a vertical bar (the anchor's handle) around the demo origin."""
    n = 2000
    return np.c_[
        rng.uniform(0.076 - BAR_HALF_THICKNESS, 0.076 + BAR_HALF_THICKNESS, n),
        rng.uniform(-0.006, 0.006, n),
        rng.uniform(0.02, 0.07, n),
    ]


def synthetic_bag(rng, yaw: float, centre=(0.1, -0.2)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cloud (N, 3), strap apex (3,), strap direction (3,)) of a box body 25 x 10 x 20 cm
    with a half-elliptic strap (9 cm rise, 7 cm half span) in its xz plane, turned by yaw."""
    body = rng.uniform([-0.125, -0.05, 0.0], [0.125, 0.05, 0.20], (6000, 3))
    t = rng.uniform(0.0, np.pi, 1500)
    strap = np.c_[0.07 * np.cos(t), rng.uniform(-0.012, 0.012, t.size), 0.19 + 0.10 * np.sin(t)]
    pts = np.vstack([body, strap])
    T = yaw_T(yaw)
    T[:2, 3] = centre
    return transform_points(T, pts), T[:3, :3] @ [0, 0, 0.29] + T[:3, 3], T[:3, :3] @ [1.0, 0, 0]


def test_minimal_rotation_turns_a_into_b():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b = rng.normal(size=3), rng.normal(size=3)
        R = minimal_rotation(a, b)
        np.testing.assert_allclose(R @ (a / np.linalg.norm(a)), b / np.linalg.norm(b), atol=1e-9)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
        assert np.linalg.det(R) == pytest.approx(1.0)
    R = minimal_rotation([1.0, 0, 0], [-1.0, 0, 0])  # opposite directions
    np.testing.assert_allclose(R @ [1.0, 0, 0], [-1.0, 0, 0], atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_demo_depth_is_the_material_before_the_origin():
    pts = handle_anchor(np.random.default_rng(1))
    np.testing.assert_allclose(approach_direction(HANDLE_DEMO, np.eye(4)), [-1.0, 0, 0])
    assert demo_depth(HANDLE_DEMO, np.eye(4), pts, 0.01) == pytest.approx(BAR_HALF_THICKNESS, abs=5e-4)
    assert demo_depth(HANDLE_DEMO, np.eye(4), None, 0.01) == 0.0


@pytest.mark.parametrize("yaw_deg", [0.0, 47.0, 130.0])
def test_top_pattern_starts_at_a_bags_strap_apex(yaw_deg):
    rng = np.random.default_rng(2)
    cloud, apex, strap_dir = synthetic_bag(rng, np.radians(yaw_deg))
    cfg = CandidateConfig(pattern="top")
    T = candidate_frames(HANDLE_DEMO, np.eye(4), None, handle_anchor(rng), cloud, cfg)
    assert T.shape == (12, 4, 4)
    for T_k in T:  # every candidate approaches straight down onto the apex
        np.testing.assert_allclose(T_k[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)
        assert np.linalg.norm(T_k[:3, 3] - apex) < 0.01
    # The demo's bar axis (x of D) lies along the strap for the best-yawed candidate (30 deg steps).
    off = [np.degrees(np.arccos(min(1.0, abs(T_k[:3, 0] @ strap_dir)))) for T_k in T]
    assert min(off) <= 15.0 + 1e-6


def test_top_point_ignores_a_single_high_outlier_in_xy():
    pts = np.r_[np.c_[np.zeros(100), np.zeros(100), np.full(100, 0.3)], [[0.05, 0.0, 0.305]]]
    p = top_point(pts, 0.01)
    assert p[2] == pytest.approx(0.305) and abs(p[0]) < 0.001


def test_side_pattern_slides_candidates_to_the_surface_of_a_long_box():
    """A 20 x 5 x 15 cm box and a cylinder demo on the axis of a 2.6 cm anchor: the ring puts
    every candidate at the box centre, 10 cm behind the near face; side puts the ones
    approaching along the length 1.3 cm behind it (the anchor's radius)."""
    rng = np.random.default_rng(3)
    box = rng.uniform([-0.10, -0.025, 0.0], [0.10, 0.025, 0.15], (20000, 3))
    demo = np.array([[0.0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0.06], [0, 0, 0, 1]])  # approach +x, close y
    t = rng.uniform(0, 2 * np.pi, 3000)
    anchor = np.c_[0.013 * np.cos(t), 0.013 * np.sin(t), rng.uniform(0, 0.15, t.size)]
    af = cloud_features(anchor)
    ring = candidate_frames(demo, np.eye(4), af, anchor, box, CandidateConfig(pattern="ring"))
    side = candidate_frames(demo, np.eye(4), af, anchor, box, CandidateConfig(pattern="side"))
    np.testing.assert_allclose(
        ring[0][:2, 3], box[:, :2].mean(0), atol=0.005
    )  # the anchor centroid is on its axis
    for k, (depth_m, T_k) in enumerate([(0.1 - 0.013, side[0]), (0.1 - 0.013, side[6])]):
        assert np.linalg.norm(T_k[:3, 3] - ring[6 * k][:3, 3]) == pytest.approx(depth_m, abs=0.003)
        np.testing.assert_allclose(T_k[:3, :3], ring[6 * k][:3, :3])  # slid, not turned
    # Approaching across the 5 cm width (along +y at yaw 90 deg): 1.3 cm behind that face.
    assert side[3][1, 3] == pytest.approx(-0.025 + 0.013, abs=0.002)
    thin = candidate_frames(demo, np.eye(4), af, anchor, box * [1, 0.4, 1], CandidateConfig(pattern="side"))
    assert thin[3][1, 3] == pytest.approx(0.0, abs=0.002)  # 2 cm of material: no deeper than its middle


def test_ring_is_the_default_and_the_type_location_comes_from_data():
    """A row chosen as `location` takes each object's declared grasp location (index data),
    not a pattern named in code; without val choices every row uses the ring."""
    cfg = TransferConfig(seed=0)
    assert cfg.candidates.pattern == "ring"
    assert chosen_config(cfg, Choices(), "bags-handle", "handle", "top").candidates.pattern == "ring"
    choices = Choices(patterns={"bags-handle": "location"})
    bag = chosen_config(cfg, choices, "bags-handle", "handle", "top")
    assert bag.candidates.pattern == "top" and cfg.candidates.pattern == "ring"
    assert chosen_config(cfg, choices, "bags-handle", "handle", "side").candidates.pattern == "side"
    with pytest.raises(ChoicesError, match="grasp location 'spiral'"):
        chosen_config(cfg, choices, "bags-handle", "handle", "spiral")
    f = cloud_features(handle_anchor(np.random.default_rng(4)))
    with pytest.raises(ValueError, match="unknown candidate pattern"):
        candidate_frames(
            HANDLE_DEMO, np.eye(4), f, None, np.zeros((20, 3)), CandidateConfig(pattern="spiral")
        )
    np.testing.assert_allclose(
        candidate_frames(
            HANDLE_DEMO, np.eye(4), f, None, handle_anchor(np.random.default_rng(4)), CandidateConfig()
        ),
        ring_candidates(
            HANDLE_DEMO, f, cloud_features(handle_anchor(np.random.default_rng(4))), CandidateConfig()
        ),
    )


# The mug-rim demo of conf (artifacts/models/rim/demo.json): straight down onto the wall
# opposite the handle, 3.3 cm from the axis, closing radially (along x of O).
RIM_DEMO = np.array([[0.0, 1, 0, -0.033], [1, 0, 0, 0], [0, 0, -1, 0.076], [0, 0, 0, 1]])


def shell(rng, centre_xy, r_in: float, r_out: float, height: float, n: int) -> np.ndarray:
    """Points of a vertical cylindrical wall (a cup without its bottom)."""
    t, r = rng.uniform(0, 2 * np.pi, n), rng.uniform(r_in, r_out, n)
    return np.c_[centre_xy[0] + r * np.cos(t), centre_xy[1] + r * np.sin(t), rng.uniform(0.0, height, n)]


def test_radial_pattern_meets_off_axis_cup_rims_square():
    """Headphones lying flat: two 4 cm cups 7 cm either side of the axis and a low band
    arching to +y. The ring from the centroid mostly misses the cup walls; radial slides
    every candidate onto material on its line and turns it to close across that wall."""
    rng = np.random.default_rng(5)
    cups = [(0.07, 0.0), (-0.07, 0.0)]
    t = rng.uniform(0.0, np.pi, 3000)
    band = np.c_[0.07 * np.cos(t), 0.1 * np.sin(t), rng.uniform(0.0, 0.015, t.size)]
    cloud = np.vstack([shell(rng, c, 0.036, 0.042, 0.04, 6000) for c in cups] + [band])
    anchor = shell(rng, (0.0, 0.0), 0.044, 0.050, 0.086, 6000)  # radial size with a handle
    af = cloud_features(anchor)
    cfg = CandidateConfig(pattern="radial")
    ring = candidate_frames(RIM_DEMO, np.eye(4), af, anchor, cloud, CandidateConfig())
    radial = candidate_frames(RIM_DEMO, np.eye(4), af, anchor, cloud, cfg)

    def on_a_cup(p):
        d = [abs(np.hypot(p[0] - c[0], p[1] - c[1]) - 0.039) for c in cups]
        return int(np.argmin(d)), min(d)

    assert sum(on_a_cup(T[:3, 3])[1] < 0.004 for T in ring) == 0
    met = 0
    for T_r, T in zip(ring, radial):
        np.testing.assert_allclose(T[2, 3], T_r[2, 3])  # slid horizontally only
        np.testing.assert_allclose(T[:3, 2], T_r[:3, 2], atol=1e-9)  # still approaching straight down
        k, dist = on_a_cup(T[:3, 3])
        if dist < 0.004:  # on the middle of a cup's wall
            met += 1
            normal = np.append(T[:2, 3] - cups[k], 0.0)
            assert abs(T[:3, 1] @ normal / np.linalg.norm(normal)) > 0.99  # closes across the wall
        elif not np.allclose(T, T_r):  # or on the band, if it moved
            assert abs(np.hypot(T[0, 3] / 0.07, T[1, 3] / 0.1) - 1.0) < 0.1
    assert met == 6  # the two candidates nearest each side of each cup


def test_val_choices_set_fitting_per_surface_and_round_trip(tmp_path):
    cfg = TransferConfig(seed=0)
    choices = Choices(
        patterns={"headphones-rim": "location"},
        surfaces={"rim": {"scale_prior": "measured", "sphere_radius": 0.25, "prune_keep": 6}},
        max_fit_error={"rim": 0.1},
        cloud_opening_surfaces=["cylinder", "rim"],
        nocs_cloud_opening_surfaces=["handle"],
        select={"rim": "feasible"},
    )
    rc = chosen_config(cfg, choices, "headphones-rim", "rim", "radial")
    assert rc.select == Select.feasible and cfg.select == Select.best
    assert (rc.candidates.pattern, rc.fit.sphere_radius, rc.fit.prune_keep) == ("radial", 0.25, 6)
    assert rc.fit.scale_prior == ScalePrior.measured and cfg.fit.scale_prior == ScalePrior.anchor
    assert rc.max_fit_error == 0.1 and rc.opening.surfaces == ["cylinder", "rim"]
    assert rc.opening.nocs_surfaces == ["handle"] and cfg.opening.nocs_surfaces == ["cylinder"]
    assert (cfg.fit.sphere_radius, cfg.fit.prune_keep) == (0.5, 2) and rc.fit.steps == cfg.fit.steps
    auto = surface_config(cfg, choices, "rim")  # --surface auto: the ring, the surface's own choices
    assert (auto.candidates.pattern, auto.fit.sphere_radius, auto.fit.prune_keep) == ("ring", 0.25, 6)
    assert auto.max_fit_error == 0.1 and auto.opening.surfaces == ["cylinder", "rim"]
    handle = surface_config(cfg, choices, "handle")  # no choice for it: transfer.fit and its threshold
    assert (handle.fit.sphere_radius, handle.fit.prune_keep) == (0.5, 2)
    assert handle.max_fit_error == cfg.max_fit_error == 0.05
    assert handle.select == Select.best and surface_config(cfg, choices, "rim").select == Select.feasible
    bowl = chosen_config(
        cfg, choices, "bowls-rim", "rim", "ring"
    )  # the surface's fit, the row's (ring) pattern
    assert bowl.candidates.pattern == "ring" and bowl.fit.sphere_radius == 0.25
    handle = chosen_config(cfg, choices, "mugs-handle", "handle", "ring")
    assert handle.fit == cfg.fit
    ring = ring_config(cfg)  # ablation ours-ring: nothing chosen on val
    assert ring.candidates.pattern == "ring" and ring.fit == cfg.fit and ring.opening == cfg.opening
    io.write_json(tmp_path / "choices.json", choices.to_json())
    assert read_choices(tmp_path / "choices.json") == choices
    older = {k: v for k, v in choices.to_json().items() if k != "nocs_cloud_opening_surfaces"}
    io.write_json(tmp_path / "older.json", older)  # a file from before NOCS had its own rule
    assert read_choices(tmp_path / "older.json").nocs_cloud_opening_surfaces is None
    io.write_json(tmp_path / "bad_nocs.json", {**older, "nocs_cloud_opening_surfaces": "handle"})
    with pytest.raises(
        ChoicesError, match=r"bad_nocs.json: nocs_cloud_opening_surfaces 'handle'; expected a list"
    ):
        read_choices(tmp_path / "bad_nocs.json")
    io.write_json(tmp_path / "bad_prior.json", {**older, "surfaces": {"rim": {"scale_prior": "cloud"}}})
    with pytest.raises(
        ChoicesError, match=r"bad_prior.json: surface 'rim' scale_prior 'cloud'; allowed: anchor, measured"
    ):
        read_choices(tmp_path / "bad_prior.json")
    assert read_choices(tmp_path / "older.json").row_fit == {}  # before rows could keep their own
    no_select = {k: v for k, v in older.items() if k != "select"}  # before the read-out was chosen
    io.write_json(tmp_path / "no_select.json", no_select)
    assert read_choices(tmp_path / "no_select.json").select == {}
    assert (
        chosen_config(cfg, read_choices(tmp_path / "no_select.json"), "bowls-rim", "rim", "ring").select
        == cfg.select
    )
    io.write_json(tmp_path / "bad_select.json", {**older, "select": {"rim": "lowest"}})
    with pytest.raises(
        ChoicesError,
        match=r"bad_select.json: select \{'rim': 'lowest'\}; expected surface -> one of best, feasible",
    ):
        read_choices(tmp_path / "bad_select.json")
    # format /1: one threshold, read as every chosen surface's
    io.write_json(tmp_path / "v1.json", {**older, "format": "surfgrasp.tune.choices/1", "max_fit_error": 0.2})
    assert read_choices(tmp_path / "v1.json").max_fit_error == {"rim": 0.2}
    io.write_json(tmp_path / "bad_err.json", {**older, "max_fit_error": {"rim": -1}})
    with pytest.raises(
        ChoicesError, match=r"bad_err.json: max_fit_error \{'rim': -1\}; expected surface -> a positive"
    ):
        read_choices(tmp_path / "bad_err.json")
    bad = {**choices.to_json(), "patterns": {"bags-handle": "top"}}
    io.write_json(tmp_path / "bad.json", bad)
    with pytest.raises(
        ChoicesError, match=r"bad.json: row 'bags-handle' pattern 'top'; allowed: ring, location"
    ):
        read_choices(tmp_path / "bad.json")


def test_a_row_that_val_set_apart_keeps_its_own_fitting_values(tmp_path):
    """choices.json's row_fit: the row's own scale_prior / sphere_radius over its surface's;
    other rows of the surface and --surface auto (no row) keep the surface's."""
    cfg = TransferConfig(seed=0)
    choices = Choices(
        surfaces={"handle": {"scale_prior": "measured", "sphere_radius": 0.25, "prune_keep": 4}},
        row_fit={"bags-handle": {"scale_prior": "anchor"}, "cups-handle": {"sphere_radius": 0.5}},
    )
    bag = chosen_config(cfg, choices, "bags-handle", "handle", "top")
    assert (bag.fit.scale_prior, bag.fit.sphere_radius, bag.fit.prune_keep) == (ScalePrior.anchor, 0.25, 4)
    cup = chosen_config(cfg, choices, "cups-handle", "handle", "ring")
    assert (cup.fit.scale_prior, cup.fit.sphere_radius) == (ScalePrior.measured, 0.5)
    mug = chosen_config(cfg, choices, "mugs-handle", "handle", "ring")
    assert (mug.fit.scale_prior, mug.fit.sphere_radius) == (ScalePrior.measured, 0.25)
    auto = surface_config(cfg, choices, "handle")
    assert (auto.fit.scale_prior, auto.fit.sphere_radius) == (ScalePrior.measured, 0.25)
    io.write_json(tmp_path / "choices.json", choices.to_json())
    assert read_choices(tmp_path / "choices.json") == choices
    for fit, message in (
        ({"prune_keep": 6}, r"row 'bags-handle' sets \['prune_keep'\]; allowed: scale_prior, sphere_radius"),
        ({"scale_prior": "cloud"}, r"row 'bags-handle' scale_prior 'cloud'; allowed: anchor, measured"),
        ({"sphere_radius": -1}, r"row 'bags-handle' sphere_radius -1; expected a positive number"),
    ):
        io.write_json(tmp_path / "bad_row.json", {**choices.to_json(), "row_fit": {"bags-handle": fit}})
        with pytest.raises(ChoicesError, match=r"bad_row.json: " + message):
            read_choices(tmp_path / "bad_row.json")
