"""Self-alignment recovers known perturbations; fitting recovers a known rigid transform.

One small model is trained once for the module on the analytic handle seen under known
rigid perturbations (shape 0, the anchor, unperturbed), so the aligned frame A is the
shape's canonical frame and H_i = T_A_D should equal inv(T_i).
"""

import numpy as np
import pytest
import torch

from surfgrasp.geometry.transforms import invert_T, rotation_error, transform_points, translation_error
from surfgrasp.training.config import FitConfig, LossWeights
from surfgrasp.training.fitting import PerturbConfig, fit_candidates, perturb_candidates
from surfgrasp.training.synthetic import random_rigid, surface_points
from tests.synthetic_model import train_synthetic

ANGLE = np.deg2rad(8.0)
TRANS = 0.04  # model units (sphere radius 0.5)


@pytest.fixture(scope="module")
def trained():
    return train_synthetic(ANGLE, TRANS)


def test_training_recovers_perturbations(trained):
    _, res, Ts = trained
    H = res.H.double().numpy()
    expected = invert_T(Ts)
    rot = np.rad2deg(rotation_error(H, expected))
    trans = translation_error(H, expected)
    assert rot[0] == 0 and trans[0] == 0  # anchor pinned
    assert np.all(rot < 2.0), rot  # from 8 deg
    assert np.all(trans < 0.01), trans  # from 0.04
    assert res.metrics["sdf_l1"] < 0.01


def _cloud(T_C0_A, seed=5):
    pts = surface_points(2000, np.random.default_rng(seed), extent=0.9)
    return transform_points(T_C0_A, pts)


def test_fitting_recovers_rigid_transform(trained):
    model = trained[0]
    T = random_rigid(2, np.deg2rad(15.0), 0.05, np.random.default_rng(3))[1]
    cfg = FitConfig(fix_scale=True)
    res = fit_candidates(model, _cloud(T), torch.eye(4)[None], cfg, torch.Generator().manual_seed(0))
    T_C0_A = res.T_C0_A[0].double().numpy()
    assert np.rad2deg(rotation_error(T_C0_A, T)) < 4.0
    assert translation_error(T_C0_A, T) < 0.02
    assert np.allclose(res.H_A_C[0].numpy() @ res.T_C0_A[0].numpy(), np.eye(4), atol=1e-5)  # T_C0_C = I


def test_batched_equals_separate_and_best_is_right(trained):
    model = trained[0]
    T = random_rigid(2, np.deg2rad(10.0), 0.03, np.random.default_rng(4))[1]
    cloud = _cloud(T)
    base = torch.tensor(np.stack([np.eye(4), T, np.eye(4)]), dtype=torch.float32)
    base[2, :3, 3] = torch.tensor([0.6, 0.0, 0.0])  # a candidate far off the surface part
    cands, s0 = perturb_candidates(base, PerturbConfig(), torch.Generator())
    cfg = FitConfig(steps=40, fix_scale=True)
    batched = fit_candidates(model, cloud, cands, cfg, torch.Generator().manual_seed(0), s0)
    for k in range(3):
        one = fit_candidates(
            model, cloud, cands[k : k + 1], cfg, torch.Generator().manual_seed(0), s0[k : k + 1]
        )
        # Same maths per candidate; only float rounding of the batched matmuls differs,
        # which Adam's normalised steps amplify a little.
        a, b = one.H_A_C[0].double().numpy(), batched.H_A_C[k].double().numpy()
        assert np.rad2deg(rotation_error(a, b)) < 0.5 and translation_error(a, b) < 5e-3
        assert torch.allclose(one.errors[0], batched.errors[k], rtol=5e-2)
    assert batched.best in (0, 1) and batched.errors[2] > batched.errors[batched.best]


def test_fit_many_is_each_fit_alone(trained):
    """Several clouds in one optimisation (clouds of different sizes, so padded; different
    candidate counts; pruning per cloud) give each cloud its own fit: the same random draws,
    candidates and pruning as alone, equal up to float rounding over a short fit (over a long
    one Adam's normalised steps amplify the rounding, as for any change of the arithmetic)."""
    from surfgrasp.training.fitting import FitProblem, fit_many

    model = trained[0]
    rng = np.random.default_rng(9)
    clouds = [
        _cloud(random_rigid(1, np.deg2rad(10.0), 0.03, rng)[0], seed=s)[: 100 + 600 * s] for s in range(3)
    ]
    cands = [
        perturb_candidates(
            torch.eye(4)[None].expand(k, 4, 4), PerturbConfig(se3_std=0.15), torch.Generator().manual_seed(k)
        )[0]
        for k in (6, 3, 8)
    ]
    cfg = FitConfig(steps=12, reselect_every=5, prune_after=4, prune_keep=2, fix_scale=False)
    prior = torch.full((3, 3), 1.2)
    problems = [
        FitProblem(clouds[0], cands[0], torch.Generator().manual_seed(0)),
        FitProblem(clouds[1], cands[1], torch.Generator().manual_seed(1), scale_prior=prior),
        FitProblem(clouds[2], cands[2], torch.Generator().manual_seed(2), scale0=torch.full((8, 3), 0.9)),
    ]
    snaps = {i: [] for i in range(3)}
    for i, p in enumerate(problems):
        p.on_snapshot = lambda step, H, alive, i=i: snaps[i].append((step, H.shape[0], int(alive.sum())))
    many = fit_many(model, problems, cfg, snapshot_every=4)
    for i, p in enumerate(problems):
        alone = fit_candidates(
            model,
            p.cloud,
            p.T_C0_C,
            cfg,
            torch.Generator().manual_seed(i),
            p.scale0,
            scale_prior=p.scale_prior,
        )
        got = many[i]
        assert got.errors.shape == alone.errors.shape == (len(cands[i]),)
        assert torch.equal(got.alive, alone.alive) and int(got.alive.sum()) == 2
        assert got.best == alone.best
        fin = torch.isfinite(alone.errors)
        assert torch.equal(fin, torch.isfinite(got.errors))
        assert torch.allclose(got.errors[fin], alone.errors[fin], rtol=1e-4, atol=1e-6)
        assert torch.allclose(got.H_A_C, alone.H_A_C, atol=1e-4)
        assert torch.equal(got.n_inside, alone.n_inside) and torch.equal(got.n_observed, alone.n_observed)
        k = len(cands[i])
        assert snaps[i] == [(0, k, k), (4, k, 2), (8, k, 2), (12, k, 2)]
    with pytest.raises(ValueError, match="scale_prior must be"):
        fit_many(model, [FitProblem(clouds[0], cands[0], torch.Generator(), scale_prior=-prior)], cfg)
    assert fit_many(model, [], cfg) == []


def test_perturbation_config():
    base = torch.eye(4)[None].repeat(2, 1, 1)
    pc = PerturbConfig(n_per_base=3, se3_std=0.2, scale_min=0.5, scale_max=2.0, add_flip=True)
    T, s = perturb_candidates(base, pc, torch.Generator().manual_seed(0))
    assert T.shape == (12, 4, 4) and s.shape == (12, 3)
    assert torch.all((s >= 0.5) & (s <= 2.0)) and torch.allclose(s[:, 0], s[:, 1])
    R = T[:, :3, :3]
    assert torch.allclose(torch.linalg.det(R), torch.ones(12), atol=1e-5)
    flip = torch.diag(torch.tensor([1.0, -1.0, -1.0, 1.0]))
    assert torch.allclose(T[6:], T[:6] @ flip)
    T0, s0 = perturb_candidates(base, PerturbConfig(), torch.Generator())
    assert torch.equal(T0, base) and torch.all(s0 == 1)


def test_free_ball_points_lie_around_each_candidate_with_clamped_distances():
    from surfgrasp.training.fitting import _free_ball

    cloud = np.random.default_rng(0).uniform(-0.3, 0.3, (500, 3))
    T = torch.eye(4).repeat(2, 1, 1)
    T[1, :3, 3] = torch.tensor([3.0, 0.0, 0.0])  # far from the cloud: every distance clamped
    cfg = FitConfig(
        n_free_ball=200, free_ball_factor=1.5, sphere_radius=0.5, loss=LossWeights(clamp_delta=0.5)
    )
    ball_C, d = _free_ball(T, cloud, cfg, torch.Generator().manual_seed(0))
    assert ball_C.shape == (2, 200, 3) and d.shape == (2, 200)
    assert torch.all(ball_C.norm(dim=-1) <= 0.75 + 1e-6)  # in each candidate's own frame
    brute = np.linalg.norm(ball_C[0].numpy()[:, None] - cloud[None], axis=-1).min(1)
    np.testing.assert_allclose(d[0].numpy(), np.minimum(brute, 0.5), atol=1e-5)
    assert torch.all(d[1] == 0.5)


def test_pruning_never_keeps_a_sphere_over_empty_space():
    from surfgrasp.training.fitting import _prune_rank

    loss = torch.tensor([5.0, 1.0, 3.0, 0.5])  # 1 scores well on 10 samples only, 3 on free space only
    n_in, n_obs = torch.tensor([256.0, 10.0, 200.0, 128.0]), torch.tensor([128.0, 10.0, 72.0, 0.0])
    rank = _prune_rank(loss, n_in, n_obs, FitConfig(min_inside=32, min_surface_inside=16))
    assert rank.topk(2, largest=False).indices.tolist() == [2, 0]
    free_only = _prune_rank(loss, n_in, n_obs, FitConfig(min_inside=32, min_surface_inside=0))
    assert free_only.topk(1, largest=False).indices.tolist() == [3]  # without the check it wins


def test_a_sphere_without_cloud_points_gets_no_finite_error(trained):
    """A candidate placed beside the cloud sees free space only: its sphere holds the free
    samples but no cloud point. It must not win on the low error that free space gives."""
    model = trained[0]
    cloud = _cloud(np.eye(4))
    base = torch.eye(4).repeat(2, 1, 1)
    base[1, 2, 3] = 1.5  # 1.5 units above a cloud of extent 0.9: no cloud point within 0.5
    cfg = FitConfig(steps=5, fix_scale=True, n_free_ball=0, bbox_pad=1.5)
    checked = fit_candidates(model, cloud, base, cfg, torch.Generator().manual_seed(0))
    assert checked.n_observed.tolist() == [cfg.n_surface, 0] and checked.n_inside[1] >= cfg.min_inside
    assert torch.isfinite(checked.errors[0]) and torch.isinf(checked.errors[1]) and checked.best == 0
    from dataclasses import replace

    unchecked = fit_candidates(
        model, cloud, base, replace(cfg, min_surface_inside=0), torch.Generator().manual_seed(0)
    )
    assert torch.isfinite(unchecked.errors[1])  # what the check removes: a finite free-space error


def test_scale_prior_lets_the_fit_reach_a_surface_larger_than_the_anchor(trained):
    """A cloud of the anchor's surface 1.8 times larger: the scale codes centred on the
    measured size (C_p = 1 / 1.8) end near 1 / 1.8 with a lower error; centred on the
    anchor's size (C_p = 1, the paper's prior) the pull to 1 holds them back."""
    model = trained[0]
    size = 1.8
    cloud = _cloud(np.eye(4)) * size
    cfg = FitConfig(steps=100)
    anchor = fit_candidates(model, cloud, torch.eye(4)[None], cfg, torch.Generator().manual_seed(0))
    code = torch.full((1, 3), 1.0 / size)
    measured = fit_candidates(
        model, cloud, torch.eye(4)[None], cfg, torch.Generator().manual_seed(0), code, scale_prior=code
    )
    c_measured = float(measured.scale[0].prod() ** (1 / 3))
    c_anchor = float(anchor.scale[0].prod() ** (1 / 3))
    assert abs(c_measured * size - 1.0) < 0.1, c_measured
    assert c_anchor * size > 1.15, c_anchor
    assert float(measured.errors[0]) < float(anchor.errors[0])
    with pytest.raises(ValueError, match="scale_prior must be"):
        fit_candidates(model, cloud, torch.eye(4)[None], cfg, torch.Generator(), scale_prior=-code)


def test_candidates_map_points_into_A_as_their_refinement_matrix_does():
    """The loop's direct map R (C * X) + V t equals transform_points(H, X) with the 4x4
    H = se3_exp(beta) diag(C, 1), values and gradients."""
    from surfgrasp.geometry.se3 import transform_points as apply_T
    from surfgrasp.training.fitting import _Candidates

    g = torch.Generator().manual_seed(5)
    c = _Candidates(4, 8, 0.5 + torch.rand(4, 3, generator=g), fix_scale=False).double()
    with torch.no_grad():
        c.beta.copy_(torch.randn(4, 6, generator=g))
    X = torch.randn(4, 20, 3, generator=g, dtype=torch.float64)
    direct, via_H = c.to_A(X), apply_T(c.H(), X)
    assert torch.allclose(direct, via_H, atol=1e-12)
    gd = torch.autograd.grad(direct.square().sum(), [c.beta, c.scale])
    gh = torch.autograd.grad(apply_T(c.H(), X).square().sum(), [c.beta, c.scale])
    assert all(torch.allclose(a, b, atol=1e-10) for a, b in zip(gd, gh))
