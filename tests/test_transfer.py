"""Transfer library: candidate rings, the baselines' known answers, and (slow) a synthetic
cloud fitted back to a known rigid transform through candidates + fit + grasp."""

import numpy as np
import pytest
import torch

from surfgrasp.geometry.transforms import rotation_error, transform_points, translation_error, yaw_T
from surfgrasp.pipeline.precision import turned
from surfgrasp.training.config import FitConfig
from surfgrasp.training.synthetic import surface_points
from surfgrasp.transfer.baselines import transfer_naive
from surfgrasp.transfer.candidates import ring_candidates
from surfgrasp.transfer.cloud import cloud_features
from surfgrasp.transfer.config import CandidateConfig, TransferConfig
from surfgrasp.transfer.surface_model import SurfaceModel

MPU = 0.07


def demo_pose() -> np.ndarray:
    """A handle-like demo: approach along +y of O, closing along x, 7 cm out, 4.5 cm up."""
    T = np.array([[0.0, 1, 0, 0.07], [0, 0, 1, 0], [1, 0, 0, 0.045], [0, 0, 0, 1]])
    return T


def place(T_W_O: np.ndarray, pts_O: np.ndarray) -> np.ndarray:
    return transform_points(T_W_O, pts_O)


def shape_points(n=3000, seed=0) -> np.ndarray:
    """An asymmetric 'object' in O: a box body plus a blob toward +x."""
    rng = np.random.default_rng(seed)
    body = rng.uniform([-0.04, -0.04, 0.0], [0.04, 0.04, 0.09], (n, 3))
    blob = rng.uniform([0.04, -0.01, 0.02], [0.08, 0.01, 0.07], (n // 4, 3))
    return np.concatenate([body, blob])


def fake_model(points_O: np.ndarray, net=None) -> SurfaceModel:
    return SurfaceModel(
        "handle", net, "anchor", demo_pose(), np.eye(4), 0.02, MPU, cloud_features(points_O), points_O
    )


def test_ring_has_the_configured_count_spacing_and_height():
    pts = shape_points()
    f = cloud_features(pts)
    cfg = CandidateConfig(count=12, yaw_step_deg=30.0)
    T = ring_candidates(demo_pose(), f, f, cfg)
    assert T.shape == (12, 4, 4)
    np.testing.assert_allclose(T[0], demo_pose(), atol=1e-12)  # same object, yaw 0: the demo itself
    # Candidate k is the first one turned by 30k deg about the vertical axis through the
    # cloud's centroid (which is not at the origin of O here: the blob shifts it to +x).
    assert not np.allclose(f.centroid_xy, 0.0)
    axis = np.eye(4)
    axis[:2, 3] = f.centroid_xy
    for k in range(12):
        turn = axis @ yaw_T(np.radians(30 * k)) @ np.linalg.inv(axis)
        np.testing.assert_allclose(T[k], turn @ T[0], atol=1e-9)
        assert T[k][2, 3] == pytest.approx(demo_pose()[2, 3])
    assert np.degrees(rotation_error(T[0], T[1])) == pytest.approx(30.0)


def test_ring_scales_with_object_size():
    pts = shape_points()
    f, big = cloud_features(pts), cloud_features(pts * 1.5)
    T = ring_candidates(demo_pose(), f, big, CandidateConfig(count=1))
    assert T[0][2, 3] == pytest.approx(1.5 * demo_pose()[2, 3], rel=1e-6)


def test_measured_scale_code_is_the_inverse_relative_size_and_anchor_keeps_one():
    from dataclasses import replace

    from surfgrasp.training.config import ScalePrior
    from surfgrasp.transfer.ours import measured_scale_code

    pts = shape_points()
    sm = fake_model(pts)
    measured = replace(TransferConfig(), fit=FitConfig(scale_prior=ScalePrior.measured))
    # 2x wider and 2x taller: cbrt(2^2 x 2) = 2; wider only: cbrt(3^2 x 1)
    assert measured_scale_code(sm, place(yaw_T(1.0), pts * 2.0), measured) == pytest.approx(0.5, rel=1e-6)
    wide = pts * np.array([3.0, 3.0, 1.0])
    assert measured_scale_code(sm, wide, measured) == pytest.approx(9.0 ** (-1 / 3), rel=1e-6)
    assert measured_scale_code(sm, pts * 2.0, TransferConfig()) is None  # anchor: the paper's C_p = 1
    assert measured_scale_code(replace(sm, anchor_features=None), pts * 2.0, measured) is None


def test_naive_reuses_the_demo_in_a_yaw_zero_frame():
    pts = shape_points()
    T_W_O = yaw_T(np.radians(90.0))
    res = transfer_naive(fake_model(pts), place(T_W_O, pts), 0.08)
    assert rotation_error(res.T_world_grasp, demo_pose()) < 1e-9  # no orientation knowledge
    np.testing.assert_allclose(
        res.T_world_pregrasp[:3, 3], res.T_world_grasp[:3, 3] - 0.08 * res.T_world_grasp[:3, 2]
    )


def test_turned_puts_the_object_at_the_requested_yaw():
    pts = shape_points(200)
    T_W_O = yaw_T(1.1)
    T_W_O[:3, 3] = [0.2, 0.1, 0.0]
    moved, T_new = turned(place(T_W_O, pts), T_W_O, np.radians(20.0))
    np.testing.assert_allclose(T_new[:3, 3], T_W_O[:3, 3], atol=1e-12)
    np.testing.assert_allclose(place(T_new, pts), moved, atol=1e-12)
    assert np.degrees(rotation_error(T_new, yaw_T(np.radians(20.0)))) == pytest.approx(0.0, abs=1e-6)


@pytest.fixture(scope="module")
def handle_model():
    """A small model trained on the analytic handle (the training shapes of tests/models), for
    1200 steps: at 600 its pick between the two ring candidates either side of 68 deg turned
    on the float rounding of training."""
    from tests.synthetic_model import train_synthetic

    return train_synthetic(np.radians(8.0), 0.04, total_steps=1200)[0].eval()


@pytest.mark.slow
@pytest.mark.parametrize("prune_after", [0, 10])
def test_synthetic_cloud_is_fitted_back_to_its_rigid_transform(handle_model, prune_after):
    """The training shape in O at the demo pose, the object turned by 68 deg (between ring
    candidates) and moved: the transferred grasp must be the demo grasp carried along."""
    from surfgrasp.transfer.ours import transfer_ours

    surf_A = surface_points(2000, np.random.default_rng(5), extent=0.9)
    pts_O = place(demo_pose(), surf_A * MPU)  # the local surface as an 'object' (A = D)
    sm = fake_model(pts_O, handle_model)
    T_W_O = yaw_T(np.radians(68.0))
    T_W_O[:3, 3] = [0.12, -0.05, 0.02]
    cfg = TransferConfig(
        seed=0,
        fit=FitConfig(fix_scale=True, prune_after=prune_after, prune_keep=4),
        candidates=CandidateConfig(scale_by_size=False),
    )
    res, fit = transfer_ours(sm, place(T_W_O, pts_O), cfg, torch.Generator().manual_seed(0), 0.08)
    T_true = T_W_O @ demo_pose()
    assert np.degrees(rotation_error(res.T_world_grasp, T_true)) < 5.0
    assert translation_error(res.T_world_grasp, T_true) < 0.02 * MPU / 0.07 * 0.5 + 0.002
    assert res.extra["candidate"] == 2  # the candidate at 60 deg
    assert fit.alive.sum() == (4 if prune_after else 12)


@pytest.mark.slow
def test_objects_fitted_in_one_batch_each_get_their_own_grasp(handle_model, monkeypatch):
    """transfer_ours_many: three objects turned differently share one optimisation (a fourth,
    with another fit setting, gets its own); each grasp is the one its object gets fitted alone
    (the same candidate, the same pose), and at 68 deg (the known answer of the test above)
    the demo grasp carried along. At other yaws the small model may settle on the torus arc's
    180-degree twin (the bump that breaks the symmetry is small): alone and batched alike."""
    from dataclasses import replace

    from surfgrasp.transfer import ours

    surf_A = surface_points(2000, np.random.default_rng(5), extent=0.9)
    pts_O = place(demo_pose(), surf_A * MPU)
    sm = fake_model(pts_O, handle_model)
    cfg = TransferConfig(
        seed=0, fit=FitConfig(fix_scale=True, prune_after=10), candidates=CandidateConfig(scale_by_size=False)
    )
    poses = []
    for deg, xy in ((68.0, (0.12, -0.05)), (130.0, (-0.1, 0.2)), (-40.0, (0.0, 0.3)), (68.0, (0.3, 0.0))):
        T = yaw_T(np.radians(deg))
        T[:3, 3] = [*xy, 0.02]
        poses.append(T)
    cfgs = [cfg, cfg, cfg, replace(cfg, fit=replace(cfg.fit, prune_keep=4))]
    requests = [
        ours.OursRequest(sm, place(T, pts_O), c, torch.Generator().manual_seed(i), 0.08)
        for i, (T, c) in enumerate(zip(poses, cfgs))
    ]
    sizes = []
    real = ours.fit_many
    monkeypatch.setattr(
        ours,
        "fit_many",
        lambda model, problems, *a, **k: sizes.append(len(problems)) or real(model, problems, *a, **k),
    )
    results = ours.transfer_ours_many(requests, batch=8)
    assert sizes == [3, 1]
    for i, ((res, fit), T) in enumerate(zip(results, poses)):
        if i in (0, 3):  # 68 deg
            T_true = T @ demo_pose()
            assert np.degrees(rotation_error(res.T_world_grasp, T_true)) < 5.0
            assert translation_error(res.T_world_grasp, T_true) < 0.02 * MPU / 0.07 * 0.5 + 0.002
        alone, _ = ours.transfer_ours(
            sm, requests[i].cloud_W, cfgs[i], torch.Generator().manual_seed(i), 0.08
        )
        assert res.extra["candidate"] == alone.extra["candidate"]
        assert np.degrees(rotation_error(res.T_world_grasp, alone.T_world_grasp)) < 1.0
        assert translation_error(res.T_world_grasp, alone.T_world_grasp) < 1e-3
        assert res.time_s > 0.0 and res.extra["fit_time_s"] == fit.wall_time_s
    assert ours.transfer_ours_many([], batch=8) == []


def test_opening_clears_the_material_between_the_fingers_only():
    from surfgrasp.transfer.config import OpeningConfig
    from surfgrasp.transfer.opening import cloud_opening

    rng = np.random.default_rng(0)
    # A 6 cm wide wall in the closing plane, and a far wall 10 cm away that must not count.
    near = np.c_[
        rng.uniform(-0.005, 0.005, 500), rng.uniform(-0.03, 0.03, 500), rng.uniform(-0.02, 0.005, 500)
    ]
    far = near + [0.0, 0.10, 0.0]
    cfg = OpeningConfig()
    width = cloud_opening(np.vstack([near, far]), np.eye(4), cfg, 0.08)
    assert width == pytest.approx(2 * np.abs(near[:, 1]).max() + 2 * cfg.clearance_m)
    assert cloud_opening(far, np.eye(4), cfg, 0.08) is None  # nothing between the fingers
    assert cloud_opening(near * [1, 3, 1], np.eye(4), cfg, 0.08) == 0.08  # capped at the hand's span


def test_only_the_configured_surfaces_open_by_the_cloud_and_nocs_has_its_own_rule():
    from surfgrasp.transfer.config import OpeningConfig
    from surfgrasp.transfer.opening import with_cloud_opening
    from surfgrasp.transfer.result import GraspResult

    rng = np.random.default_rng(1)
    body = np.c_[
        rng.uniform(-0.005, 0.005, 500), rng.uniform(-0.03, 0.03, 500), rng.uniform(-0.02, 0.005, 500)
    ]
    cfg = OpeningConfig()
    assert cfg.surfaces == ["cylinder"]
    assert cfg.nocs_surfaces == ["cylinder"]
    for method in ("ours", "naive", "nocs_20deg"):  # the configured rules agree
        for surface, opened in (("cylinder", True), ("handle", False), ("rim", False)):
            r = GraspResult(method, surface, np.eye(4), np.eye(4), 0.024, float("nan"), True, 0.0)
            out = with_cloud_opening(r, body, cfg, 0.08)
            assert out.opening_m == (
                pytest.approx(2 * np.abs(body[:, 1]).max() + 2 * cfg.clearance_m) if opened else 0.024
            )
    every = OpeningConfig(surfaces=["handle", "rim", "cylinder"])
    r = GraspResult("ours", "handle", np.eye(4), np.eye(4), 0.024, 0.01, True, 0.0)
    assert with_cloud_opening(r, body, every, 0.08).opening_m > 0.07
    nocs_handles = OpeningConfig(nocs_surfaces=["handle", "cylinder"])  # NOCS's rule differs
    for method, opened in (("ours", False), ("naive", False), ("nocs_20deg", True), ("nocs_0deg", True)):
        r = GraspResult(method, "handle", np.eye(4), np.eye(4), 0.024, float("nan"), True, 0.0)
        assert (with_cloud_opening(r, body, nocs_handles, 0.08).opening_m > 0.05) == opened, method


def test_ours_ring_is_ours_itself_where_val_chose_only_for_nocs(monkeypatch):
    """Ablation ours-ring is not fitted again where the row's chosen config differs from the
    ring's only in what NOCS reads (its opening rule, chosen on NOCS's val trials); any choice
    that ours reads (fitting, candidates, its opening rule) means a fit of its own."""
    from dataclasses import replace
    from types import SimpleNamespace

    from surfgrasp.pipeline import transfer as stage
    from surfgrasp.transfer.choices import ring_config
    from surfgrasp.transfer.result import GraspResult

    tc = TransferConfig()
    ring = ring_config(tc)
    nocs_only = replace(ring, opening=replace(ring.opening, nocs_surfaces=["cylinder", "handle", "rim"]))
    assert nocs_only != ring and stage.same_for_ours(ring, nocs_only)
    assert not stage.same_for_ours(ring, replace(nocs_only, fit=replace(ring.fit, prune_keep=4)))
    assert not stage.same_for_ours(ring, replace(ring, candidates=replace(ring.candidates, pattern="top")))
    assert not stage.same_for_ours(ring, replace(ring, opening=replace(ring.opening, surfaces=["rim"])))

    fits = []

    def fake_many(requests, snapshot_every=0, batch=8):
        fits.append([r.cfg for r in requests])
        return [(replace(ours), None) for _ in requests]

    monkeypatch.setattr(stage, "transfer_ours_many", fake_many)
    monkeypatch.setattr(stage, "transfer_candidates_only", lambda *a, **k: "candidates-only")
    monkeypatch.setattr(stage, "baseline_methods", lambda *a, **k: [])
    rec = SimpleNamespace(scan=SimpleNamespace(points=np.zeros((4, 3), np.float32)))
    monkeypatch.setattr(stage, "load_scan", lambda path: rec)
    ours = GraspResult("ours", "rim", np.eye(4), np.eye(4), 0.02, 0.01, True, 1.5, {"candidate": 3})
    state = {"models": {"rim": None}, "hyper": {}, "abl_pts": {("rim", tc.fit.sphere_radius): None}}

    def run(chosen):
        job = stage.TransferJob(
            "mugs-rim", "m", 0, "rim", "m.npz", chosen, tc, 0, 0.1, ablate=True, trace=False
        )
        ((results, _),) = stage.run_jobs(state, [job])
        assert [r if isinstance(r, str) else r.method for r in results] == [
            "ours",
            "ours-ring",
            "candidates-only",
        ]
        return results[0], results[1]

    own, ring_res = run(nocs_only)
    assert fits == [[nocs_only]] and ring_res.extra["same_as"] == "ours"
    assert ring_res.T_world_grasp is own.T_world_grasp and own.method == "ours"
    chosen = replace(nocs_only, fit=replace(ring.fit, prune_keep=4))
    fits.clear()
    own, ring_res = run(chosen)
    assert fits == [[chosen], [ring]] and "same_as" not in ring_res.extra


def _fit_of(frames_m: list[np.ndarray], errors: list[float]):
    """A finished fit (training/fitting.py FitResult) of candidates at the given frames (metres,
    model units MPU) with the given errors and unit scale."""
    from surfgrasp.training.fitting import FitResult

    K = len(frames_m)
    T = torch.tensor(np.stack(frames_m), dtype=torch.float32)
    T[:, :3, 3] /= MPU
    err = torch.tensor(errors, dtype=torch.float32)
    eye = torch.eye(4).repeat(K, 1, 1)
    return FitResult(
        err, torch.full((K,), 64), torch.full((K,), 32), eye, T, eye, torch.zeros(K, 8), torch.zeros(K, 6),
        torch.ones(K, 3), int(torch.argmin(err)), 0.0, torch.isfinite(err),
    )  # fmt: skip


def test_select_feasible_takes_the_lowest_error_candidate_whose_grasp_passes_the_cloud_checks():
    """A bar along x of G at the origin. Candidate 0 (the lowest error) sits 6 cm beside it and
    would close on air; candidate 1 holds it between the pads; candidate 2 was pruned."""
    from dataclasses import replace

    from surfgrasp.transfer.config import Select
    from surfgrasp.transfer.ours import candidate_order, select_grasp

    rng = np.random.default_rng(0)
    t, a = rng.uniform(-0.03, 0.03, 600), rng.uniform(0, 2 * np.pi, 600)
    cloud = np.stack([t, 0.006 * np.cos(a), 0.006 * np.sin(a)], axis=1)
    beside = np.eye(4)
    beside[1, 3] = 0.06
    fit = _fit_of([beside, np.eye(4), np.eye(4)], [0.01, 0.02, float("inf")])
    assert candidate_order(fit) == [0, 1]
    sm = SurfaceModel("handle", None, "anchor", np.eye(4), np.eye(4), 0.03, MPU, None, None)
    cfg = TransferConfig()
    assert cfg.select == Select.best
    best = select_grasp(sm, cloud, cfg, fit, 0.05)
    assert best.extra["candidate"] == 0 and best.fit_error == pytest.approx(0.01)
    np.testing.assert_allclose(best.T_world_grasp[:3, 3], [0, 0.06, 0], atol=1e-6)
    feas = select_grasp(sm, cloud, replace(cfg, select=Select.feasible), fit, 0.05)
    extra = feas.extra
    assert (extra["candidate"], extra["best_candidate"], extra["select_feasible"]) == (1, 0, True)
    assert feas.fit_error == pytest.approx(0.02) and feas.accepted and feas.opening_m == pytest.approx(0.03)
    np.testing.assert_allclose(feas.T_world_grasp, np.eye(4), atol=1e-6)
    np.testing.assert_allclose(feas.T_world_pregrasp[:3, 3], [0, 0, -0.05], atol=1e-6)
    # no candidate passes (the bar moved away from both): the best candidate's grasp, said so
    far = select_grasp(sm, cloud + [0.0, 0.0, 0.3], replace(cfg, select=Select.feasible), fit, 0.05)
    assert (far.extra["candidate"], far.extra["select_feasible"]) == (0, False)
