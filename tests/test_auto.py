"""`--surface auto`: the feasibility checks, the calibration and the rules (transfer/auto.py,
transfer/feasibility.py), and stage `auto`'s bookkeeping (pipeline/auto.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from surfgrasp.pipeline.auto import (
    ObjectFits,
    auto_entries,
    calibrate,
    chosen_objects,
    group_objects,
    rule_summary,
)
from surfgrasp.transfer.auto import (
    Calibration,
    CalibrationError,
    Logistic,
    SurfaceFit,
    effective_rule,
    fit_logistic,
    pick,
    read_calibration,
)
from surfgrasp.transfer.config import AutoRule, FeasibilityConfig
from surfgrasp.transfer.feasibility import Feasibility, grasp_feasibility
from surfgrasp.transfer.result import GraspResult

CFG = FeasibilityConfig()


def bar(x0: float = 0.0, y0: float = 0.0, z0: float = 0.0, radius: float = 0.006, n: int = 600) -> np.ndarray:
    """Points on a rod along x of G (a handle bar) of the given radius, centred at (x0, y0, z0)."""
    rng = np.random.default_rng(0)
    t = rng.uniform(-0.03, 0.03, n)
    a = rng.uniform(0, 2 * np.pi, n)
    return np.stack([x0 + t, y0 + radius * np.cos(a), z0 + radius * np.sin(a)], axis=1)


def pose(t=(0.0, 0.0, 0.0), yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = t
    return T


# -- feasibility --------------------------------------------------------------------------
def test_a_bar_between_open_pads_is_feasible_in_any_frame():
    T = pose((0.3, -0.2, 0.1), yaw=1.1)
    cloud = (T[:3, :3] @ bar().T).T + T[:3, 3]
    f = grasp_feasibility(cloud, T, opening_m=0.03, approach_m=0.05, cfg=CFG)
    assert f.feasible and f.pad_points > 50 and f.contact_points == 0


def test_closing_on_air_is_not_feasible():
    f = grasp_feasibility(bar(z0=0.05), np.eye(4), opening_m=0.03, approach_m=0.0, cfg=CFG)
    assert f.pad_points == 0 and not f.feasible


def test_an_opening_narrower_than_the_bar_hits_it_on_the_approach():
    f = grasp_feasibility(bar(radius=0.02), np.eye(4), opening_m=0.02, approach_m=0.05, cfg=CFG)
    assert f.contact_points > CFG.max_contact_points and not f.feasible


def test_the_approach_sweeps_the_pre_grasp_offset():
    # material 16 cm behind the pads, behind the hand's back at the grasp (12.9 cm): hit only
    # when the hand comes from a pre-grasp further back than that
    wall = np.array([[0.0, 0.03, -0.16 + 0.001 * k] for k in range(10)])
    cloud = np.vstack([bar(), wall])
    near = grasp_feasibility(cloud, np.eye(4), 0.03, approach_m=0.0, cfg=CFG)
    far = grasp_feasibility(cloud, np.eye(4), 0.03, approach_m=0.1, cfg=CFG)
    assert near.contact_points == 0 and near.feasible
    assert far.contact_points == 10 and not far.feasible


# -- calibration --------------------------------------------------------------------------
def test_logistic_calibration_falls_with_the_fit_error_and_stays_finite_when_separable():
    errs = [0.005, 0.008, 0.01, 0.012, 0.05, 0.08, 0.1, 0.2]
    lifted = [True, True, True, True, False, False, False, False]
    m = fit_logistic(errs, [True] * 8, lifted, ridge=1.0)
    assert m.b < 0 and np.isfinite(m.a) and np.isfinite(m.b)
    assert m.c == 0.0  # feasibility did not vary: no slope
    assert m.p(0.006, True) > 0.8 and m.p(0.15, True) < 0.2
    assert (m.n, m.successes) == (8, 4)
    assert m.p(float("nan"), True) == 0.0


def test_logistic_calibration_recovers_a_known_model():
    rng = np.random.default_rng(1)
    x = rng.uniform(np.log(0.002), np.log(0.2), 6000)
    f = rng.uniform(size=x.size) < 0.5
    a, b, c = -8.0, -2.0, 1.5  # p = sigmoid(a + b log e + c f): one half at e = exp(-4) when f = 0
    y = rng.uniform(size=x.size) < 1 / (1 + np.exp(-(a + b * x + c * f)))
    m = fit_logistic(np.exp(x), f, y, ridge=0.0)
    assert m.a == pytest.approx(a, abs=0.6) and m.b == pytest.approx(b, abs=0.15)
    assert m.c == pytest.approx(c, abs=0.3)


def test_feasibility_sets_the_chance_apart_at_the_same_fit_error():
    # what val shows for the handle model: it fits boxes as well as mugs, but only the mug
    # grasps are feasible, and only they lift
    errs = [0.004, 0.004, 0.01, 0.01] * 3
    feasible = [True, False, True, False] * 3
    m = fit_logistic(errs, feasible, feasible, ridge=1.0)
    assert m.c > 0 and m.p(0.01, True) > 0.7 and m.p(0.01, False) < 0.3


def test_all_lifts_give_a_high_but_finite_chance():
    m = fit_logistic([0.01, 0.02, 0.03], [True] * 3, [True] * 3, ridge=1.0)
    assert 0.9 < m.p(0.02, True) < 1.0


def test_calibration_file_round_trip_and_errors(tmp_path):
    cal = Calibration({"handle": Logistic(-3.0, -1.5, 2.0, 10, 6)}, AutoRule.calibrated)
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(cal.to_json()))
    back = read_calibration(path)
    assert back.rule is AutoRule.calibrated and back.surfaces["handle"] == cal.surfaces["handle"]
    bad = {**cal.to_json(), "rule": "best"}
    path.write_text(json.dumps(bad))
    with pytest.raises(
        CalibrationError, match=r"calibration.json: rule 'best'; allowed: calibrated_feasible"
    ):
        read_calibration(path)
    path.write_text(json.dumps({**cal.to_json(), "surfaces": {"rim": {"a": 1.0}}}))
    with pytest.raises(CalibrationError, match="surface 'rim' needs finite numbers a, b, c"):
        read_calibration(path)
    path.write_text(json.dumps({"format": "other"}))
    with pytest.raises(CalibrationError, match="format 'other'"):
        read_calibration(path)


# -- rules --------------------------------------------------------------------------------
def fit(
    surface: str, err: float, p: float | None, feasible: bool = True, accepted: bool = True
) -> SurfaceFit:
    res = GraspResult("ours", surface, np.eye(4), np.eye(4), 0.03, err, accepted, 0.0)
    return SurfaceFit(surface, res, Feasibility(10, 0 if feasible else 9, feasible), p)


def test_rules_pick_by_error_chance_and_feasibility():
    # the box case: the handle model fits an edge best but its grasp is not executable
    fits = [fit("handle", 0.007, 0.6, feasible=False), fit("cylinder", 0.02, 0.9), fit("rim", 0.03, 0.2)]
    assert pick(fits, AutoRule.raw) == 0
    assert pick(fits, AutoRule.raw_feasible) == 1
    assert pick(fits, AutoRule.calibrated) == 1
    assert pick(fits, AutoRule.calibrated_feasible) == 1
    # a low raw error with a low calibrated chance loses to a higher chance
    fits = [fit("handle", 0.01, 0.3), fit("rim", 0.02, 0.7)]
    assert pick(fits, AutoRule.raw) == 0 and pick(fits, AutoRule.calibrated) == 1


def test_no_feasible_grasp_falls_back_to_all_and_rejected_grasps_come_last():
    fits = [fit("handle", 0.02, 0.5, feasible=False), fit("rim", 0.01, 0.4, feasible=False)]
    assert pick(fits, AutoRule.raw_feasible) == 1 and pick(fits, AutoRule.calibrated_feasible) == 0
    fits = [fit("handle", 0.2, 0.9, accepted=False), fit("rim", 0.04, 0.1)]
    assert pick(fits, AutoRule.calibrated) == 1 and pick(fits, AutoRule.raw) == 1


def test_a_missing_calibration_falls_back_to_the_raw_twin(caplog):
    fits = [fit("handle", 0.01, None), fit("rim", 0.02, 0.9)]
    assert effective_rule(AutoRule.calibrated_feasible, fits) is AutoRule.raw_feasible
    assert effective_rule(AutoRule.calibrated, fits) is AutoRule.raw
    assert "no calibration for handle" in caplog.text
    assert effective_rule(AutoRule.raw, fits) is AutoRule.raw


# -- stage auto's bookkeeping ---------------------------------------------------------------
def test_objects_per_family_keep_index_order():
    index = [
        {"name": f"{f}{i}", "family": f, "split": s} for s in ("val", "test") for f in "ab" for i in range(3)
    ]
    got = chosen_objects(index, ["a", "b"], "test", 2)
    assert [e["name"] for e in got] == ["a0", "a1", "b0", "b1"]
    assert len(chosen_objects(index, ["a"], "val", 0)) == 3


def test_grouped_objects_are_scored_apart_and_their_val_part_joins_val():
    """A group's objects (data.prepare.external's ``group``) are not chosen as a split's, even
    with every object of a split asked for; a group takes all of its own in index order. In
    the stage, its val objects join val and its test objects are scored under its name."""
    index = [{"name": f"a{i}", "family": "a", "split": "test"} for i in range(2)]
    index.insert(1, {"name": "r0", "family": "a", "split": "test", "group": "real"})
    index.append({"name": "r1", "family": "b", "split": "val", "group": "real"})
    index.append({"name": "v0", "family": "a", "split": "val"})
    assert [e["name"] for e in chosen_objects(index, ["a", "b"], "test", 0)] == ["a0", "a1"]
    assert [e["name"] for e in chosen_objects(index, ["a", "b"], "val", 0)] == ["v0"]
    assert [e["name"] for e in group_objects(index, "real")] == ["r0", "r1"]
    assert group_objects(index, "other") == []
    entries = auto_entries(index, ["a", "b"], 0, 0, ["real", "other"])
    names = {k: [e["name"] for e in v] for k, v in entries.items()}
    assert names == {"val": ["v0", "r1"], "test": ["a0", "a1"], "real": ["r0"], "other": []}
    assert auto_entries(index, ["a", "b"], 0, 0, []).keys() == {"val", "test"}


@pytest.mark.parametrize("group", ["val", "test", "train", ""])
def test_a_split_name_is_refused_as_a_group(group, root, tmp_path):
    from surfgrasp.artifacts import Workspace
    from surfgrasp.config.compose import ConfigError, compose_config, validate
    from surfgrasp.pipeline.auto import run_fits

    cfg = validate(compose_config(["experiment=smoke"], root / "conf"), "smoke")
    cfg.auto.groups = ["real", group]
    with pytest.raises(ConfigError, match=f"auto.groups: '{group}' is not a group name"):
        run_fits(cfg, Workspace(tmp_path), None)


def test_calibration_and_rule_scores_on_known_outcomes():
    # two surfaces; the handle fits everything well but lifts only the first two objects
    objs = []
    for k in range(6):
        fits = [fit("handle", 0.01 + 0.001 * k, None, feasible=k < 2), fit("rim", 0.03, None)]
        objs.append(ObjectFits(f"o{k}", "mug", "val", fits, [k < 2, True], [0.1, 0.2]))
    cal = calibrate(objs, ["handle", "rim"], ridge=1.0)
    assert cal["handle"].successes == 2 and cal["rim"].successes == 6
    assert rule_summary(objs, AutoRule.raw)["success_rate"] == pytest.approx(2 / 6)
    assert rule_summary(objs, AutoRule.raw_feasible)["success_rate"] == 1.0
    assert rule_summary(objs, AutoRule.raw_feasible)["n"] == 6


def test_stage_auto_keeps_the_configured_rule_on_a_one_object_gain(tmp_path, monkeypatch):
    """Val: on one of 6 mugs the handle fits best but is not feasible and does not lift, the
    rim lifts. `raw` (configured here) lifts 5, the feasible rules 6: one object, below
    auto.min_gain (2), so `raw` stays; with min_gain 1 the first listed best rule wins."""
    from omegaconf import OmegaConf

    import surfgrasp.pipeline.auto as stage
    from surfgrasp.artifacts import Workspace
    from surfgrasp.config.compose import compose_config
    from surfgrasp.config.schema import Config

    objs = []
    for k in range(6):
        fits = [fit("handle", 0.01, None, feasible=k > 0), fit("rim", 0.03, None)]
        objs.append(ObjectFits(f"o{k}", "mug", "val", fits, [k > 0, True], [0.1, 0.2]))
    monkeypatch.setattr(stage, "read_choices", lambda path: None)
    monkeypatch.setattr(stage, "run_fits", lambda cfg, ws, choices: (objs, ["handle", "rim"]))
    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), compose_config([])))
    assert cfg.auto.min_gain == 2
    cfg.auto.rule = AutoRule.raw
    calibration, metrics, _ = stage.run_auto(cfg, Workspace(tmp_path))
    val = metrics["val"]["rules"]
    assert val["raw"]["success_rate"] == pytest.approx(5 / 6) and val["raw_feasible"]["success_rate"] == 1.0
    assert calibration.rule is AutoRule.raw and metrics["rule"] == "raw" and metrics["min_gain"] == 2
    cfg.auto.min_gain = 1
    calibration, metrics, _ = stage.run_auto(cfg, Workspace(tmp_path))
    assert metrics["rule"] == "calibrated_feasible" and calibration.rule is AutoRule.calibrated_feasible
