"""Train / val / test splits, the yaws per scanned object, n = objects x yaws, the val choice rule."""

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

from surfgrasp.config.schema import (
    GraspLocations,
    PrepareConfig,
    SplitCount,
    SplitCounts,
)
from surfgrasp.eval.stats import most_successes as pick
from surfgrasp.objects.params import FamilyParams
from surfgrasp.objects.registry import generate_object
from surfgrasp.pipeline.evaluate import OURS_ABLATION_KEY, Attempt, summarise
from surfgrasp.pipeline.prepare import (
    ObjectEntry,
    check_disjoint,
    procedural_entries,
    split_names,
)
from surfgrasp.pipeline.scan import yaw_seed
from surfgrasp.sim.lift import LiftResult

FAMILIES = ("mug", "bowl", "bottle", "can", "box", "bag", "headphones", "prim_cylinder", "prim_cuboid")
NEW_FAMILIES = ("cup", "pitcher")  # added later: val and test objects only


def prepare_cfg(train=3, val=2, test=4, seed=0, test_seed=1000, families=FAMILIES) -> PrepareConfig:
    """``families`` get these counts, the others none."""
    counts = SplitCounts(
        **{
            f: SplitCount(train, val, test) if f in families else SplitCount()
            for f in FAMILIES + NEW_FAMILIES
        }
    )
    return PrepareConfig(
        seed=seed,
        test_seed=test_seed,
        counts=counts,
        families=FamilyParams(),
        grasp_locations=GraspLocations(),
        trace_objects=0,
    )


def test_splits_are_disjoint_and_test_has_its_own_seed_stream():
    entries = procedural_entries(prepare_cfg())
    by_split = {s: {(e.family, e.seed) for e in entries if e.split == s} for s in ("train", "val", "test")}
    assert [len(v) for v in by_split.values()] == [27, 18, 36]
    assert not (by_split["train"] & by_split["val"]) and not (
        by_split["test"] & (by_split["train"] | by_split["val"])
    )
    # the test stream does not move with the train/val counts or the train/val seed ...
    test = {e.name: e.seed for e in entries if e.split == "test"}
    other = procedural_entries(prepare_cfg(train=7, val=6, seed=5))
    assert {e.name: e.seed for e in other if e.split == "test"} == test
    # ... and changes with its own seed
    moved = procedural_entries(prepare_cfg(test_seed=1001))
    assert not set(test.values()) & {e.seed for e in moved if e.split == "test"}


def test_adding_families_leaves_the_existing_objects_unchanged():
    """Each family has its own seed stream (prepare.object_seed hashes the family name), and
    the new families come last: cups and pitchers append objects, the others keep theirs."""
    before = procedural_entries(prepare_cfg())
    after = procedural_entries(prepare_cfg(families=FAMILIES + NEW_FAMILIES))
    assert after[: len(before)] == before  # names, seeds and order
    assert {e.family for e in after[len(before) :]} == set(NEW_FAMILIES)
    assert len(after) - len(before) == len(NEW_FAMILIES) * (3 + 2 + 4)
    # known answers: seeds of the demo's objects (seed 0, test_seed 1000) before cups and pitchers
    seeds = {e.name: e.seed for e in after}
    assert (seeds["mug_train_000"], seeds["mug_test_000"]) == (2438765842, 3585536899)
    assert (seeds["bag_val_001"], seeds["headphones_test_003"]) == (1173339992, 3041656810)


def test_no_shared_geometry_across_splits():
    """Objects of different splits are different meshes (cans: quick to generate)."""
    entries = [e for e in procedural_entries(prepare_cfg(train=2, val=2, test=2)) if e.family == "can"]
    digests = {}
    for e in entries:
        mesh = generate_object("can", e.seed).mesh
        digests[e.name] = hashlib.sha256(np.round(mesh.vertices, 6).tobytes()).hexdigest()
    assert len(set(digests.values())) == len(entries) == 6


def test_a_shared_seed_is_an_error_naming_both_objects():
    a, b = (
        ObjectEntry("can_train_000", "can", "train", 7, "procedural"),
        ObjectEntry("can_test_003", "can", "test", 7, "p"),
    )
    with pytest.raises(ValueError, match="can_train_000 and can_test_003 share seed 7"):
        check_disjoint([a, b])
    check_disjoint(
        [a, ObjectEntry("mug_test_000", "mug", "test", 7, "procedural")]
    )  # other family: other geometry


def test_split_names_and_unknown_split():
    index = [
        {"name": "a", "split": "val", "family": "mug"},
        {"name": "b", "split": "test", "family": "mug"},
        {"name": "c", "split": "val", "family": "bag"},
    ]
    assert split_names(index, "val") == ["a", "c"] and split_names(index, "val", ["bag"]) == ["c"]
    with pytest.raises(ValueError, match="unknown split 'holdout'"):
        split_names(index, "holdout")


def test_each_yaw_of_an_object_has_its_own_seed():
    seeds = {yaw_seed(0, "mug_test_000", k) for k in range(3)}
    assert len(seeds) == 3 and yaw_seed(0, "mug_test_000", 1) == yaw_seed(0, "mug_test_000", 1)


def lift(success: bool) -> LiftResult:
    return LiftResult(
        success, 0.1, 0.0, 0.2 if success else 0.0, 0.01, (success, success), "" if success else "x", 10
    )


def test_n_is_objects_times_yaws_and_ablations_run_on_the_first_yaw():
    eye = np.eye(4)
    attempts, results = [], []
    for obj in ("m0", "m1"):
        for k in range(3):
            attempts.append(Attempt("mugs-handle", obj, "ours", eye, 0.03, eye, 0.0, k))
            results.append(lift(k != 2))
        attempts.append(Attempt("mugs-handle", obj, "ours-ring", eye, 0.03, eye, 0.0, 0))
        results.append(lift(obj == "m0"))
    m = summarise(attempts, results)["mugs-handle"]
    assert m["ours"]["n"] == 6 and m["ours"]["success_rate"] == pytest.approx(4 / 6)
    assert m[OURS_ABLATION_KEY]["n"] == 2 and m[OURS_ABLATION_KEY]["success_rate"] == 1.0
    assert m["ours-ring"]["n"] == 2 and m["ours-ring"]["success_rate"] == 0.5


def cell(k: int, n: int) -> dict:
    return {"success_rate": k / n, "n": n}


def test_val_pick_takes_the_most_successes_and_a_tie_keeps_the_current_value():
    assert pick({0.25: cell(5, 6), 0.5: cell(4, 6)}, 0.5) == 0.25
    assert pick({0.25: cell(5, 6), 0.5: cell(5, 6)}, 0.5) == 0.5
    assert pick({"ring": cell(3, 6), "location": cell(3, 6)}, "ring") == "ring"
    assert pick({4: cell(2, 6), 6: cell(2, 6)}, 8) == 4  # current not tried: the first listed


def test_candidates_only_scores_the_candidate_that_puts_the_surface_on_the_cloud():
    from surfgrasp.geometry.transforms import yaw_T
    from surfgrasp.transfer.ablations import candidate_distances

    rng = np.random.default_rng(0)
    surface = rng.uniform(-0.02, 0.02, (300, 3)) * [1, 1, 0.1] + [0.05, 0, 0]  # a small patch off the axis
    T = np.stack([yaw_T(a) for a in np.radians(np.arange(0, 360, 30))])
    cloud = surface @ T[4][:3, :3].T + T[4][:3, 3]
    d = candidate_distances(T, surface, cloud)
    assert int(np.argmin(d)) == 4 and d[4] < 1e-9 and np.all(np.delete(d, 4) > 0.005)


def _tiny_model(root):
    import torch

    from surfgrasp.models.config import HyperConfig, ModelConfig
    from surfgrasp.models.local_surface import LocalSurfaceModel

    return LocalSurfaceModel(
        ModelConfig(code_dim=8, hidden=16, hyper=HyperConfig(hidden=16)), torch.Generator().manual_seed(0)
    )


def _tiny_fit(model, seed):
    import torch

    from surfgrasp.training.config import FitConfig
    from surfgrasp.training.fitting import fit_candidates

    cloud = np.random.default_rng(seed).uniform(-0.3, 0.3, (200, 3))
    T = torch.eye(4).repeat(3, 1, 1)
    T[:, 0, 3] = torch.tensor([0.0, 0.1, -0.1])
    fit = fit_candidates(
        model, cloud, T, FitConfig(steps=4, n_free_pool=256), torch.Generator().manual_seed(seed)
    )
    return fit.errors.numpy(), fit.T_C0_A.numpy()


@pytest.mark.slow
def test_transfer_workers_give_the_serial_results_in_order(tmp_path):
    """Stage transfer's worker pool (single-threaded workers) returns what a serial run does."""
    from surfgrasp.transfer.pool import map_jobs

    serial = map_jobs(_tiny_fit, [0, 1, 2], _tiny_model, tmp_path, processes=1)
    pooled = map_jobs(_tiny_fit, [0, 1, 2], _tiny_model, tmp_path, processes=2)
    for (e1, T1), (e2, T2) in zip(serial, pooled):
        np.testing.assert_allclose(e1, e2, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(T1, T2, rtol=1e-5, atol=1e-6)


def _chunk_fit(model, seeds):
    return [(len(seeds), *_tiny_fit(model, s)) for s in seeds]


def test_batches_group_by_key_in_order_and_cap_the_size():
    from surfgrasp.transfer.pool import batches

    jobs = ["a1", "b1", "a2", "a3", "b2", "a4"]
    assert batches(jobs, 2, key=lambda j: j[0]) == [[0, 2], [3, 5], [1, 4]]
    assert batches(jobs, 4) == [[0, 1, 2, 3], [4, 5]]
    assert batches([], 3) == []
    with pytest.raises(ValueError, match="batch size must be at least 1, got 0"):
        batches(jobs, 0)


@pytest.mark.slow
def test_batched_workers_give_the_serial_results_in_job_order(tmp_path):
    """map_batches hands out the same chunks whatever the process count and returns the
    outputs in the order of the jobs, not of the chunks."""
    from surfgrasp.transfer.pool import map_batches

    def key(seed):
        return seed % 2

    serial = map_batches(_chunk_fit, [0, 1, 2, 3, 4], _tiny_model, tmp_path, 1, 2, key=key)
    pooled = map_batches(_chunk_fit, [0, 1, 2, 3, 4], _tiny_model, tmp_path, 2, 2, key=key)
    assert [n for n, _, _ in serial] == [2, 2, 2, 2, 1]  # chunks [0, 2], [4], [1, 3]
    for seed, (a, b) in enumerate(zip(serial, pooled)):
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])
        np.testing.assert_allclose(a[1], _tiny_fit(_tiny_model(tmp_path), seed)[0], rtol=1e-5, atol=1e-6)


def _loaded_by(root: Path) -> dict:
    """A worker state that leaves one file per load: <root>/load-<pid>-<n>."""
    n = len(list(Path(root).glob(f"load-{os.getpid()}-*")))
    (Path(root) / f"load-{os.getpid()}-{n}").touch()
    return {"pid": os.getpid()}


def _pid_and_square(state, job):
    return state["pid"], job * job


def _pid_and_next(job):
    return os.getpid(), job + 1


@pytest.mark.slow
def test_workers_are_kept_across_maps_and_load_each_state_once(tmp_path):
    """One Workers pool for several maps (tune's rounds of fits and lifts): the same results
    as without it, on the same (at most 2) worker processes throughout, each worker loading
    a loader's state once however many maps use it; stopped when the block ends."""
    from surfgrasp.transfer.pool import Workers, map_batches, map_jobs

    jobs = list(range(8))
    serial = map_batches(_chunk_fit, [0, 1, 2, 3, 4], _tiny_model, tmp_path, 1, 2, key=_parity)
    with Workers(2) as workers:
        first = map_jobs(_pid_and_square, jobs, _loaded_by, tmp_path, 2, workers=workers)
        plain = workers.map(_pid_and_next, jobs)
        second = map_jobs(_pid_and_square, jobs, _loaded_by, tmp_path, 2, workers=workers)
        fits = map_batches(
            _chunk_fit, [0, 1, 2, 3, 4], _tiny_model, tmp_path, 2, 2, key=_parity, workers=workers
        )
    assert [v for _, v in first] == [v for _, v in second] == [j * j for j in jobs]
    assert [v for _, v in plain] == [j + 1 for j in jobs]
    pids = {p for p, _ in first + second + plain}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    loads = sorted(f.name for f in tmp_path.glob("load-*"))
    assert loads == sorted(f"load-{p}-0" for p in {p for p, _ in first + second})
    for a, b in zip(serial, fits):
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])
    assert workers._pool is None


def _parity(seed):
    return seed % 2


class FakeRunner:
    """ValRunner with known val outcomes: success by (row, setting) and opening rule."""

    def __init__(self, rows, locations, outcome):
        self._rows, self._loc, self._outcome, self.cache, self.yaws = rows, locations, outcome, {}, 1

    def rows(self):
        return list(self._rows)

    def objects(self, row):
        return 4

    def locations(self, row):
        return self._loc[row]

    def run(self, jobs):
        from surfgrasp.pipeline.tune import Outcome

        for row, st in jobs:
            self.cache[(row, st)] = [Outcome(f"o{i}", 0, *self._outcome(row, st, i)) for i in range(4)]

    def outcomes(self, row, st):
        return self.cache[(row, st)]

    def nocs_outcomes(self, rows):
        """NOCS at 0 and 20 deg error: on handles only the cloud's opening holds at 20 deg
        (the bar is displaced across the pads); on rims both openings hold."""
        from surfgrasp.pipeline.tune import NocsOutcome

        out = {}
        for row in rows:
            handle = self._rows[row] == "handle"
            out[row] = [
                NocsOutcome(
                    f"o{i}", 0, e, {"own": e == 0 or not handle, "cloud": True}, {"own": 0.3, "cloud": 0.4}
                )
                for i in range(4)
                for e in (0.0, 20.0)
            ]
        return out


def test_tune_changes_a_setting_only_where_val_shows_it_helps():
    from omegaconf import OmegaConf

    from surfgrasp.config.compose import compose_config
    from surfgrasp.config.schema import Config
    from surfgrasp.pipeline.tune import run_tune

    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), compose_config([])))
    rows = {"mugs-handle": "handle", "bags-handle": "handle", "bowls-rim": "rim"}

    def outcome(row, st, i):
        ok = True
        if row == "bags-handle":  # the bag's declared location (top) lifts 4/4, the ring 1/4
            ok = st.pattern == "location" or i == 0
        if row == "bowls-rim":  # the smaller sphere lifts 4/4, the default 1/4; prune_keep ties
            ok = st.sphere_radius == 0.25 or i < 1
        if row == "mugs-handle":  # the measured scale prior lifts 4/4, the anchor's 2/4; rims tie
            ok = st.scale_prior == "measured" or i in (0, 3)
        # one fit per handle row between the two thresholds; the rim's is above both
        err = (0.2 if row == "bowls-rim" else 0.07) if i == 3 else 0.01
        return err, {"own": ok, "cloud": ok and i > 0}, {"own": 0.2, "cloud": 0.2}

    runner = FakeRunner(
        rows, {"mugs-handle": {"ring"}, "bags-handle": {"top"}, "bowls-rim": {"ring"}}, outcome
    )
    choices, metrics, trials = run_tune(cfg, None, runner)
    assert choices.patterns == {"mugs-handle": "ring", "bags-handle": "location", "bowls-rim": "ring"}
    keep = cfg.transfer.fit.prune_keep  # prune_keep ties: the configured value stays
    assert keep in cfg.tune.prune_keep and len(cfg.tune.prune_keep) > 1
    assert cfg.transfer.fit.scale_prior == "anchor" and set(cfg.tune.scale_prior) == {"anchor", "measured"}
    assert choices.surfaces == {
        "handle": {"scale_prior": "measured", "sphere_radius": 0.5, "prune_keep": keep},
        "rim": {"scale_prior": "anchor", "sphere_radius": 0.25, "prune_keep": keep},
    }
    prior = metrics["evidence"]["scale_prior"]
    # pooled over the handle rows at the configured max_fit_error (0.05 rejects each row's i = 3):
    # 6 against 4 of 8, the gain of tune.min_gain (2) that moves a surface off its configured value
    assert cfg.tune.min_gain == 2
    assert prior["handle"]["measured"]["success_rate"] == 0.75 and prior["handle"]["anchor"]["n"] == 8
    assert prior["handle"]["anchor"]["success_rate"] == 0.5
    assert metrics["evidence"]["scale_prior_by_row"]["mugs-handle"]["anchor"]["success_rate"] == 0.25
    # bags lift 3/4 under both priors: no row needs its own value (tune.row_margin)
    assert cfg.tune.row_margin == 2 and choices.row_fit == {}
    # per surface: the handle's i = 3 fits lift under 0.1; the rim's do not count at either, a
    # tie that keeps the configured 0.05
    assert choices.max_fit_error == {"handle": 0.1, "rim": 0.05}
    assert metrics["evidence"]["max_fit_error"]["rim"]["0.1"]["success_rate"] == 0.75
    assert choices.cloud_opening_surfaces == []  # own opening holds more
    # NOCS's rule from its own trials: the cloud on handles (8/8 vs 4/8); rims tie, so the
    # configured rule (transfer.opening.nocs_surfaces) stays
    assert "rim" not in cfg.transfer.opening.nocs_surfaces
    assert choices.nocs_cloud_opening_surfaces == ["handle"]
    nocs = metrics["evidence"]["nocs_opening"]
    assert nocs["handle"]["own"]["success_rate"] == 0.5 and nocs["handle"]["cloud"]["n"] == 16
    assert metrics["evidence"]["nocs_opening_by_yaw_error"]["handle"]["own"] == {
        f"{e:g}": (1.0 if e == 0 else 0.0 if e == 20 else None) for e in cfg.transfer.nocs.yaw_errors_deg
    }
    assert metrics["evidence"]["pattern"]["bags-handle"]["ring"]["success_rate"] == 0.25
    assert metrics["evidence"]["sphere_radius_by_row"]["bowls-rim"]["0.5"]["success_rate"] == 0.25
    # the final rows under their surface's threshold: the rim's 0.05 rejects its i = 3 fit
    assert metrics["rows"]["bowls-rim"]["n"] == 4 and metrics["rows"]["bowls-rim"]["success_rate"] == 0.75
    assert metrics["rows"]["mugs-handle"]["success_rate"] == 1.0
    assert trials and {"row", "setting", "fit_error", "success_own_opening"} <= set(trials[0])


def test_val_pick_moves_off_the_current_value_only_on_the_margin():
    def ev(**k):
        return {v: {"success_rate": n / 6, "n": 6} for v, n in k.items()}

    assert pick(ev(anchor=6, measured=4), "measured", 2) == "anchor"
    assert pick(ev(anchor=5, measured=4), "measured", 2) == "measured"
    assert pick(ev(anchor=5, measured=4), "measured", 1) == "anchor"
    assert pick(ev(anchor=4, measured=4), "anchor", 1) == "anchor"
    assert pick(ev(anchor=4, measured=4), "cloud", 3) == "anchor"  # current not tried: the best
    with pytest.raises(ValueError, match="margin must be at least 1, got 0"):
        pick(ev(anchor=4), "anchor", 0)


def test_tune_keeps_the_configured_value_on_a_one_trial_gain():
    """The handle's pooled val trials: sphere 0.25 lifts 8 of 8 and the configured 0.5 lifts 7
    of 8. One trial is below tune.min_gain (2): 0.5 stays; with min_gain 1 the gain moves it."""
    from omegaconf import OmegaConf

    from surfgrasp.config.compose import compose_config
    from surfgrasp.config.schema import Config
    from surfgrasp.pipeline.tune import run_tune

    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), compose_config([])))
    assert cfg.transfer.fit.sphere_radius == 0.5 and cfg.tune.min_gain == 2
    rows = {"mugs-handle": "handle", "cups-handle": "handle"}

    def outcome(row, st, i):
        ok = st.sphere_radius == 0.25 or not (row == "cups-handle" and i == 1)
        return 0.01, {"own": ok, "cloud": ok}, {"own": 0.2, "cloud": 0.2}

    def radius(min_gain):
        cfg.tune.min_gain = min_gain
        runner = FakeRunner(rows, {r: {"ring"} for r in rows}, outcome)
        choices, metrics, _ = run_tune(cfg, None, runner)
        ev = metrics["evidence"]["sphere_radius"]["handle"]
        assert (ev["0.25"]["success_rate"], ev["0.5"]["success_rate"]) == (1.0, 0.875)
        return choices.surfaces["handle"]["sphere_radius"]

    assert radius(2) == 0.5
    assert radius(1) == 0.25


def test_tune_lets_a_row_keep_its_own_value_only_where_val_shows_it_needs_one():
    """Pooled over the handle rows the measured prior wins (6 vs 5 of 12), but bags lift 4/4
    with the anchor's and 1/4 with it: bags keep the anchor's prior, and the sphere radius is
    then chosen with bags fitted at it. The radii tie pooled (9 vs 9: the configured 0.5
    stays), but mugs lift 4/4 at 0.25 and 1/4 at 0.5: mugs keep 0.25. tune.min_gain is 1 here,
    so that the pooled one-trial gain moves the surface (the row rule under test)."""
    from omegaconf import OmegaConf

    from surfgrasp.config.compose import compose_config
    from surfgrasp.config.schema import Config
    from surfgrasp.pipeline.tune import run_tune

    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), compose_config([])))
    assert cfg.transfer.fit.sphere_radius == 0.5 and cfg.tune.row_margin == 2
    cfg.tune.min_gain = 1
    rows = {"mugs-handle": "handle", "bags-handle": "handle", "cups-handle": "handle"}

    def outcome(row, st, i):
        measured, small = st.scale_prior == "measured", st.sphere_radius == 0.25
        if row == "cups-handle":
            ok = measured
        elif row == "mugs-handle":
            ok = small or i == 0
        else:  # bags: at the anchor's prior the larger sphere
            ok = i == 0 or (not measured and not small)
        return 0.01, {"own": ok, "cloud": ok}, {"own": 0.2, "cloud": 0.2}

    runner = FakeRunner(rows, {r: {"ring"} for r in rows}, outcome)
    choices, metrics, _ = run_tune(cfg, None, runner)
    keep = cfg.transfer.fit.prune_keep
    assert choices.surfaces == {
        "handle": {"scale_prior": "measured", "sphere_radius": 0.5, "prune_keep": keep}
    }
    assert choices.row_fit == {
        "bags-handle": {"scale_prior": "anchor"},
        "mugs-handle": {"sphere_radius": 0.25},
    }
    by_row = metrics["evidence"]["sphere_radius_by_row"]
    assert by_row["bags-handle"]["0.5"]["success_rate"] == 1.0  # fitted at its own (anchor) prior
    assert metrics["rows"]["mugs-handle"]["setting"] == f"ring/measured/r0.25/keep{keep}"
    assert metrics["rows"]["bags-handle"]["setting"] == f"ring/anchor/r0.5/keep{keep}"
    assert all(metrics["rows"][r]["success_rate"] == 1.0 for r in rows)


def test_tune_skips_rows_without_a_model_or_val_objects():
    """A row whose families have no val object (a family configured with val: 0) has no
    evidence to choose from: tune leaves it out instead of failing on it."""
    from omegaconf import OmegaConf

    from surfgrasp.config.compose import compose_config
    from surfgrasp.config.schema import Config
    from surfgrasp.pipeline.tune import ValRunner

    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), compose_config([])))
    vr = ValRunner.__new__(ValRunner)  # no models or scans needed for the row list
    vr.cfg, vr.models = cfg, {"handle": object(), "rim": object()}
    vr.index = [
        {"name": "mug_val_000", "family": "mug", "split": "val"},
        {"name": "cup_test_000", "family": "cup", "split": "test"},  # no val cup
        {"name": "bowl_val_000", "family": "bowl", "split": "val"},
    ]
    assert vr.rows() == ["mugs-handle", "mugs-rim", "bowls-rim"]


def test_tune_reads_out_the_feasible_candidate_only_where_val_shows_it_lifts_more():
    """Both read-outs of the same fits (Outcome.feasible: the select: feasible grasp where it is
    another candidate's). Rims: the best fit's grasp lifts 1 of 4, the feasible candidate's 4 of
    4 (its fit error 0.03, under the threshold): feasible. Handles: one trial more (below
    tune.min_gain): best stays."""
    from omegaconf import OmegaConf

    from surfgrasp.config.compose import compose_config
    from surfgrasp.config.schema import Config
    from surfgrasp.pipeline.tune import run_tune

    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), compose_config([])))
    assert cfg.transfer.select.value == "best" and cfg.tune.min_gain == 2
    rows = {"mugs-handle": "handle", "bowls-rim": "rim"}

    def outcome(row, st, i):
        if row == "bowls-rim":
            best = i == 0
            feasible = {rule: (0.03, True, 0.1) for rule in ("own", "cloud")} if i > 0 else {}
        else:
            best = i != 1
            feasible = {rule: (0.02, True, 0.1) for rule in ("own", "cloud")} if i == 1 else {}
        return 0.01, {"own": best, "cloud": best}, {"own": 0.2, "cloud": 0.2}, feasible

    runner = FakeRunner(rows, {r: {"ring"} for r in rows}, outcome)
    choices, metrics, trials = run_tune(cfg, None, runner)
    assert choices.select == {"handle": "best", "rim": "feasible"}
    # chosen with prune_keep (the feasible read-out looks among the kept candidates); the fake
    # outcomes do not depend on it, so the configured prune_keep stays
    ev, keep = metrics["evidence"]["select"], cfg.transfer.fit.prune_keep
    assert set(ev["rim"]) == {f"keep{k}/{x}" for k in cfg.tune.prune_keep for x in ("best", "feasible")}
    assert (
        ev["rim"][f"keep{keep}/best"]["success_rate"],
        ev["rim"][f"keep{keep}/feasible"]["success_rate"],
    ) == (
        0.25,
        1.0,
    )
    assert ev["handle"][f"keep{keep}/feasible"]["success_rate"] == 1.0
    assert metrics["evidence"]["prune_keep"]["handle"][str(keep)]["success_rate"] == 0.75  # best read-out
    assert choices.surfaces["rim"]["prune_keep"] == keep
    assert metrics["rows"]["bowls-rim"]["select"] == "feasible"
    assert metrics["rows"]["bowls-rim"]["success_rate"] == 1.0
    # the threshold step, after it, scores the feasible read-out
    assert metrics["evidence"]["max_fit_error"]["rim"]["0.05"]["success_rate"] == 1.0
    rim = next(t for t in trials if t["row"] == "bowls-rim" and t["object"] == "o1")
    assert rim["feasible_own_opening"] == {"fit_error": 0.03, "success": True}
    assert "feasible_own_opening" not in next(t for t in trials if t["object"] == "o0")
