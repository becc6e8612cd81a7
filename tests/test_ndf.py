"""NDF baseline: equivariance of the VN layers and the encoder, invariance of the descriptors,
a small trained model's occupancy on held-out shapes, the pose optimisation's known answer,
and the train_ndf stage on a tiny workspace."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from surfgrasp import io
from surfgrasp.geometry.grasp import grasp_errors
from surfgrasp.geometry.transforms import make_T, rot_z
from surfgrasp.ndf.clouds import fps_subsamples
from surfgrasp.ndf.config import CloudSampling, NdfModelConfig, NdfTransferConfig
from surfgrasp.ndf.data import OccupancyShape, ShapeBank
from surfgrasp.ndf.model import NdfNet, cloud_descriptors, encode_cloud, load_ndf, random_rotations
from surfgrasp.ndf.vn import VNLeakyReLU, VNLinear, VNPointNet
from surfgrasp.transfer.ndf import encode_demo, transfer_ndf

TINY = NdfModelConfig(
    latent_channels=16,
    encoder_hidden=16,
    encoder_layers=2,
    decoder_hidden=32,
    decoder_layers=3,
    encoder_knn=8,
)


def rotation(seed: int) -> torch.Tensor:
    return random_rotations(1, torch.Generator().manual_seed(seed))[0]


def asymmetric_cloud(n: int, seed: int) -> torch.Tensor:
    """A lumpy, asymmetric cloud (a mug-like body plus a side blob), centred."""
    g = torch.Generator().manual_seed(seed)
    body = torch.randn(n, 3, generator=g) * torch.tensor([0.4, 0.3, 0.5])
    blob = torch.randn(n // 4, 3, generator=g) * 0.1 + torch.tensor([0.6, 0.0, 0.2])
    p = torch.cat([body, blob])
    return p - p.mean(0)


def test_vn_layers_commute_with_rotations():
    torch.manual_seed(0)
    x = torch.randn(5, 7, 3)
    R = rotation(1)
    for layer in (VNLinear(7, 4), VNLeakyReLU(7, 0.2), VNLeakyReLU(7, 0.0)):
        torch.testing.assert_close(layer(x @ R.T), layer(x) @ R.T, atol=1e-5, rtol=1e-5)


def test_vn_relu_is_not_linear():
    """The learned-direction ReLU changes some vectors (else equivariance would be trivial)."""
    torch.manual_seed(0)
    act = VNLeakyReLU(8, 0.0)
    x, y = torch.randn(100, 8, 3), torch.randn(100, 8, 3)
    assert (act(x) - x).abs().max() > 1e-2 and (act(x + y) - act(x) - act(y)).abs().max() > 1e-2


def test_encoder_latent_rotates_with_the_cloud():
    torch.manual_seed(0)
    enc = VNPointNet(hidden=16, layers=2, latent=8, negative_slope=0.2, knn=8)
    p = asymmetric_cloud(200, 0)[None]
    R = rotation(2)
    z, zr = enc(p), enc(p @ R.T)
    assert z.abs().max() > 1e-4  # a non-trivial latent
    torch.testing.assert_close(zr, z @ R.T, atol=1e-5, rtol=1e-4)


def test_descriptors_are_invariant_to_rotating_cloud_and_queries_together():
    torch.manual_seed(0)
    net = NdfNet(TINY)
    p = asymmetric_cloud(200, 1)[None]
    q = torch.randn(1, 50, 3)
    R = rotation(3)
    logits, d = net.decode(net.encode(p), q)
    logits_r, d_r = net.decode(net.encode(p @ R.T), q @ R.T)
    assert d.shape == (1, 50, TINY.decoder_hidden * TINY.decoder_layers)
    torch.testing.assert_close(d_r, d, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(logits_r, logits, atol=1e-5, rtol=1e-4)
    # ... but rotating the queries alone changes them: the descriptor sees the pose.
    assert (net.decode(net.encode(p), q @ R.T)[1] - d).abs().max() > 1e-3


def test_factored_first_layer_and_layerwise_l1_are_the_written_functions():
    """activations() folds the first layer per cloud; it must equal the linear layer on the
    concatenated invariants, and descriptor_l1 (no concatenation) the mean absolute
    difference of the full descriptors, in value and in its gradient with respect to q."""
    torch.manual_seed(0)
    net = NdfNet(TINY)
    with torch.no_grad():
        z = net.encode(asymmetric_cloud(200, 6)[None]).expand(3, -1, -1)
        target = net.decode(z[:1], torch.randn(1, 40, 3))[1][0]
    q = torch.randn(3, 40, 3)
    first = torch.relu(net.hidden[0](net.invariants(z, q)))
    torch.testing.assert_close(net.activations(z, q)[0], first, atol=1e-5, rtol=1e-5)
    qa, qb = q.clone().requires_grad_(True), q.clone().requires_grad_(True)
    written = (net.decode(z, qa)[1] - target).abs().mean(dim=(1, 2))
    fast = net.descriptor_l1(z, qb, target)
    torch.testing.assert_close(fast, written, atol=1e-6, rtol=1e-5)
    assert fast.min() > 1e-3  # not trivially zero
    written.sum().backward()
    fast.sum().backward()
    torch.testing.assert_close(qb.grad, qa.grad, atol=1e-6, rtol=1e-4)


def test_translation_is_removed_by_centring():
    torch.manual_seed(0)
    net = NdfNet(TINY)
    cloud = asymmetric_cloud(200, 2).double().numpy() * 0.05
    q = np.random.default_rng(0).normal(size=(40, 3)) * 0.05
    shift = np.array([0.3, -1.2, 0.7])
    a, b = encode_cloud(net, cloud), encode_cloud(net, cloud + shift)
    da = cloud_descriptors(net, a, a.to_units(q)[None])
    db = cloud_descriptors(net, b, b.to_units(q + shift)[None])
    torch.testing.assert_close(db, da, atol=1e-5, rtol=1e-4)


def test_subsampled_encoding_is_equivariant():
    """encode_cloud(points, repeats): the mean latent of subsamples is still equivariant
    (cloud and queries turned together: same descriptors) and translation-free, centred on
    the whole cloud's mean; a cloud no larger than ``points`` is encoded whole."""
    torch.manual_seed(0)
    net = NdfNet(TINY)
    cloud = asymmetric_cloud(2000, 4).double().numpy() * 0.05
    q = np.random.default_rng(1).normal(size=(40, 3)) * 0.05
    R = rotation(5).double().numpy()
    shift = np.array([0.2, 0.1, -0.4])
    a = encode_cloud(net, cloud, 200, 8, np.random.default_rng(0))
    b = encode_cloud(net, cloud @ R.T + shift, 200, 8, np.random.default_rng(0))
    da = cloud_descriptors(net, a, a.to_units(q)[None])
    db = cloud_descriptors(net, b, b.to_units(q @ R.T + shift)[None])
    torch.testing.assert_close(db, da, atol=1e-4, rtol=1e-3)
    np.testing.assert_allclose(a.centre_m, cloud.mean(0))
    small = cloud[:150]
    torch.testing.assert_close(encode_cloud(net, small, 200, 8).z, encode_cloud(net, small).z)


def min_spacing(points: np.ndarray) -> float:
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    return float(d[np.triu_indices(len(points), 1)].min())


def test_farthest_point_subsamples_spread_evenly_and_start_at_random():
    """Farthest-point subsamples are points of the cloud, distinct, spaced far more evenly than
    a random subsample of the same size (its closest pair several times further apart), and
    differ with their start; a cloud no larger than n comes back whole."""
    cloud = asymmetric_cloud(3000, 7).numpy().astype(np.float64)
    sub = fps_subsamples(cloud, 128, 3, np.random.default_rng(0))
    assert sub.shape == (3, 128, 3)
    dist_to_cloud = np.linalg.norm(sub[0][:, None] - cloud[None], axis=-1).min(1)
    assert dist_to_cloud.max() < 1e-9  # every point is a cloud point
    assert len(np.unique(sub[0], axis=0)) == 128
    random = cloud[np.random.default_rng(0).choice(len(cloud), 128, replace=False)]
    assert min_spacing(sub[0]) > 3 * min_spacing(random)
    assert not np.allclose(sub[0], sub[1])
    small = cloud[:100]
    np.testing.assert_array_equal(
        fps_subsamples(small, 128, 2, np.random.default_rng(0)), np.stack([small] * 2)
    )


def test_fps_encoding_is_equivariant_and_translation_free():
    """Farthest-point subsampling depends only on distances, so with the same starts a turned
    and moved cloud gives the same subsamples turned and moved: the descriptors of queries
    turned and moved with it are the same."""
    torch.manual_seed(0)
    net = NdfNet(replace(TINY, cloud_sampling=CloudSampling.fps))
    cloud = asymmetric_cloud(2000, 8).double().numpy() * 0.05
    q = np.random.default_rng(2).normal(size=(40, 3)) * 0.05
    R = rotation(6).double().numpy()
    shift = np.array([-0.3, 0.5, 0.2])
    a = encode_cloud(net, cloud, 200, 4, np.random.default_rng(0))
    b = encode_cloud(net, cloud @ R.T + shift, 200, 4, np.random.default_rng(0))
    da = cloud_descriptors(net, a, a.to_units(q)[None])
    db = cloud_descriptors(net, b, b.to_units(q @ R.T + shift)[None])
    torch.testing.assert_close(db, da, atol=1e-4, rtol=1e-3)
    np.testing.assert_allclose(b.centre_m, a.centre_m @ R.T + shift, atol=1e-9)


def test_shape_bank_draws_fps_clouds_from_its_pool():
    """With ``fps_points`` the bank's clouds are its farthest-point subsamples (centred, turned,
    scaled), and asking for another cloud size names both sizes."""
    rng = np.random.default_rng(3)
    shapes = [box_shape(rng, f"b{i}") for i in range(2)]
    bank = ShapeBank(shapes, fps_points=64, fps_pool=3, seed=0)
    gen = torch.Generator().manual_seed(0)
    cloud, _, _ = bank.batch([1, 0], 64, 16, 1.0, gen)
    pool = bank.pools[1].double().numpy()
    c = cloud[0].double().numpy()  # R (p - mean) for one p of the pool
    spreads = [np.sort(np.linalg.norm(p - p.mean(0), axis=1)) for p in pool]
    assert min(np.abs(np.sort(np.linalg.norm(c, axis=1)) - s).max() for s in spreads) < 1e-5
    with pytest.raises(ValueError, match="holds 64-point clouds, not 128"):
        bank.batch([0], 128, 16, 1.0, gen)


def test_given_starts_are_where_the_optimisation_begins():
    """With starts given as grasp poses and 0 steps, the grasp returned is the start with
    the lowest loss, exactly (the inverse of the query-pose parametrisation)."""
    torch.manual_seed(0)
    net = NdfNet(replace(TINY, units_per_m=10.0)).eval()
    cloud_O = asymmetric_cloud(600, 6).double().numpy() * 0.04
    T_O_G = make_T(rot_z(0.3), [0.05, 0.0, 0.04])
    cfg = NdfTransferConfig(seed=0, query_points=50, steps=0, demo_points=800, encode_points=0)
    demo = encode_demo(net, cloud_O, T_O_G, 0.04, "handle", cfg, seed=0)
    T_W_O = make_T(rot_z(np.radians(35.0)), [0.3, 0.1, 0.0])
    cloud_W = cloud_O @ T_W_O[:3, :3].T + T_W_O[:3, 3]
    starts = np.stack([T_W_O @ T_O_G @ make_T(rot_z(a), [0.01 * a, 0.0, 0.0]) for a in (0.0, 0.4, -0.7)])
    res = transfer_ndf(net, demo, cloud_W, cfg, torch.Generator().manual_seed(0), 0.05, starts_T_W_G=starts)
    j = res.extra["start"]
    assert res.extra["starts"] == 3 and j == 0  # the carried demo pose matches its own descriptors best
    np.testing.assert_allclose(res.T_world_grasp, starts[j], atol=1e-5)


def box_shape(rng: np.random.Generator, name: str) -> OccupancyShape:
    """A random box: surface points on its faces, queries half inside (exact labels)."""
    half = rng.uniform(0.02, 0.05, size=3)
    face = rng.integers(0, 3, size=3000)
    surf = rng.uniform(-1, 1, size=(3000, 3)) * half
    surf[np.arange(3000), face] = np.sign(rng.uniform(-1, 1, 3000)) * half[face]
    q = rng.uniform(-1.6, 1.6, size=(6000, 3)) * half
    inside = np.all(np.abs(q) < half, axis=1)
    return OccupancyShape(
        name, surf.astype(np.float32), q.astype(np.float32), np.where(inside, -1.0, 1.0).astype(np.float32)
    )


@pytest.mark.slow
def test_small_model_predicts_occupancy_of_held_out_boxes():
    """Trained for a few seconds on 8 random boxes (rotated each step), the model labels
    the queries of 4 unseen boxes; about 24% of the queries are inside, so "all empty"
    would score 0.76 accuracy and IoU 0: the threshold asks for accuracy >= 0.85 and IoU >= 0.5."""
    from surfgrasp.ndf.config import NdfTrainConfig
    from surfgrasp.pipeline.train_ndf import occupancy_scores

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    train = ShapeBank([box_shape(rng, f"train{i}") for i in range(8)])
    val = ShapeBank([box_shape(rng, f"val{i}") for i in range(4)])
    cfg = replace(TINY, units_per_m=10.0)
    net = NdfNet(cfg)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    gen = torch.Generator().manual_seed(0)
    p = train.occupied_fraction()
    loss_fn = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor((1 - p) / p))
    for _ in range(250):
        cloud, q, y = train.batch(
            torch.randint(8, (4,), generator=gen).tolist(), 128, 256, cfg.units_per_m, gen
        )
        loss = loss_fn(net(cloud, q), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    scores = occupancy_scores(
        net, val, NdfTrainConfig(seed=0, cloud_points=128, val_rotations=2), cfg.units_per_m
    )
    assert scores["val_accuracy"] >= 0.85 and scores["val_iou"] >= 0.5, scores


@pytest.mark.slow
def test_transfer_recovers_the_demo_grasp_on_a_turned_and_moved_copy():
    """Known answer: the test cloud is the demo cloud turned by 50 deg about z and moved;
    the descriptors match exactly at the demo's query points carried along, so the best of
    10 starts must land there: grasp within 1 cm and 10 deg of the carried demo grasp."""
    import trimesh

    from surfgrasp.objects.registry import generate_object

    torch.manual_seed(0)
    net = NdfNet(replace(TINY, units_per_m=10.0)).eval()
    mug = generate_object("mug", 7)
    cloud_O = np.asarray(trimesh.sample.sample_surface(mug.mesh, 800, seed=0)[0])
    T_O_G = mug.grasps["handle"].T_obj_grasp
    cfg = NdfTransferConfig(seed=0, query_points=200, starts=10, steps=150, demo_points=800, encode_points=0)
    demo = encode_demo(net, cloud_O, T_O_G, 0.04, "handle", cfg, seed=0)
    T_W_O = make_T(rot_z(np.radians(50.0)), [0.4, -0.2, 0.01])
    cloud_W = cloud_O @ T_W_O[:3, :3].T + T_W_O[:3, 3]
    res = transfer_ndf(net, demo, cloud_W, cfg, torch.Generator().manual_seed(0), 0.05)
    pos, rot = grasp_errors(res.T_world_grasp, T_W_O @ T_O_G)
    assert res.method == "ndf" and res.surface == "handle" and len(res.extra["start_losses"]) == 10
    assert res.fit_error == min(res.extra["start_losses"])
    assert pos < 0.01 and np.degrees(rot) < 10.0, (pos, np.degrees(rot), res.extra["start_losses"])
    R = res.T_world_grasp[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-6)


def write_tiny_workspace(root: Path) -> None:
    """data/meshes/index.json and data/sdf/<obj>.npz of 2 train mugs (small samples)."""
    from surfgrasp.objects.registry import generate_object
    from surfgrasp.sdf.sampler import SampleSpec, sample_sdf

    (root / "dvc.yaml").write_text("stages: {}\n")
    (root / "pyproject.toml").write_text("")
    spec = SampleSpec(3000, 0.9, 0.0025, 1.0, 0.05, 800, 3)
    entries = []
    for i in range(2):
        name = f"mug_train_{i:03d}"
        obj = generate_object("mug", 100 + i)
        io.save_npz(
            root / "data" / "sdf" / f"{name}.npz",
            sample_sdf(obj.mesh, spec, np.random.default_rng(i)).arrays(),
        )
        entries.append(
            {
                "name": name,
                "family": "mug",
                "split": "train",
                "seed": 100 + i,
                "source": "procedural",
                "grasps": sorted(obj.grasps),
            }
        )
    io.write_json(root / "data" / "meshes" / "index.json", {"objects": entries})


@pytest.mark.slow
def test_train_ndf_stage_writes_model_metrics_and_resumes(tmp_path, monkeypatch):
    from surfgrasp.artifacts import Workspace
    from surfgrasp.config.compose import compose_config, validate
    from surfgrasp.pipeline.train_ndf import train_ndf
    from surfgrasp.tracking.mlflow_run import NullRun
    from surfgrasp.tracking.trace import Trace, read_entities
    from surfgrasp.training.checkpoint import load_latest

    write_tiny_workspace(tmp_path)
    cfg = validate(
        compose_config(["experiment=smoke"], Path(__file__).resolve().parents[1] / "conf"), "smoke"
    )
    ws = Workspace(tmp_path)
    with Trace(tmp_path / "t.rrd", "test", True) as trace:
        m = train_ndf(cfg, ws, NullRun(), trace, progress=False)
    assert m["training_shapes"] == 2 + cfg.ndf.train.extra_shapes and m["steps"] == cfg.ndf.train.steps
    assert 0.0 <= m["val_iou"] <= 1.0 and m["resumed_at"] == 0 and m["val_history"]
    net = load_ndf(ws.model_dir("ndf"))
    assert net.cfg == cfg.ndf.model
    assert any(e.endswith("/predicted_occupied") for e in read_entities(tmp_path / "t.rrd"))
    recorded = load_latest(ws.ndf_checkpoint_dir).meta["scalars"]["train_wall_s"]
    t0 = time.perf_counter()
    with Trace(tmp_path / "t2.rrd", "test", False) as trace:
        again = train_ndf(cfg, ws, NullRun(), trace, progress=False)
    resume_s = time.perf_counter() - t0
    assert again["resumed_at"] == cfg.ndf.train.steps  # the finished checkpoint is picked up
    assert again["val_iou"] == pytest.approx(m["val_iou"])
    # ... and reports the training's last loss and time, not its own (no steps, no loss)
    assert again["final_bce"] == m["final_bce"] and np.isfinite(again["final_bce"])
    assert again["final_train_accuracy"] == m["final_train_accuracy"]
    assert 0.0 < recorded <= m["train_wall_s"]
    assert recorded <= again["train_wall_s"] <= recorded + resume_s
    # Other code (DVC reruns the stage after a code change): the old checkpoints are dropped.
    monkeypatch.setattr("surfgrasp.hygiene.code_digest", lambda: "other code")
    with Trace(tmp_path / "t3.rrd", "test", False) as trace:
        fresh = train_ndf(cfg, ws, NullRun(), trace, progress=False)
    assert fresh["resumed_at"] == 0 and fresh["val_iou"] == pytest.approx(m["val_iou"])


def test_runner_gives_ndf_on_the_scan_and_ndf_cad_on_the_posed_mesh(tmp_path):
    """Both methods per object, labelled, timed, with the row's demonstration; the CAD cloud
    lies on the mesh at the given pose."""
    import trimesh

    from surfgrasp.artifacts import Workspace
    from surfgrasp.ndf.model import NdfMissingError
    from surfgrasp.objects.registry import generate_object
    from surfgrasp.pipeline.precision import METHODS, Case, Context, candidate_grasps, case_candidates
    from surfgrasp.transfer.config import TransferConfig
    from surfgrasp.transfer.ndf_runner import NdfRunner, cad_cloud
    from surfgrasp.transfer.surface_model import SurfaceModel

    mug = generate_object("mug", 3)
    ws = Workspace(tmp_path)
    ws.object_dir("mug_test_000").mkdir(parents=True)
    mug.mesh.export(ws.object_dir("mug_test_000") / "mesh.obj")
    T_W_O = make_T(rot_z(0.4), [0.1, 0.2, 0.0])
    pts = cad_cloud(ws, "mug_test_000", T_W_O, 300, seed=0)
    back = (pts - T_W_O[:3, 3]) @ T_W_O[:3, :3]
    assert np.abs(trimesh.proximity.signed_distance(mug.mesh, back[:50])).max() < 1e-4
    anchor = np.asarray(trimesh.sample.sample_surface(mug.mesh, 500, seed=1)[0])
    T_O_G = mug.grasps["handle"].T_obj_grasp
    sm = SurfaceModel("handle", None, "mug_train_000", T_O_G, np.eye(4), 0.035, 0.07, None, anchor)
    cfg = NdfTransferConfig(
        seed=0,
        query_points=30,
        starts=2,
        steps=2,
        demo_points=300,
        cad_points=300,
        encode_points=100,
        encode_repeats=2,
    )
    runner = NdfRunner(NdfNet(TINY).eval(), cfg)
    assert runner.runs_row("mugs-handle") and not runner.runs_row("bowls-rim")
    scan = pts[pts[:, 0] > np.median(pts[:, 0])]  # a partial view
    out = runner.transfer(ws, sm, "mug_test_000", scan, T_W_O, seed=5, offset_m=0.05)
    assert [r.method for r in out] == ["ndf", "ndf-cad"] and all(r.opening_m == 0.035 for r in out)
    stats = runner.time_stats()
    assert stats["ndf"]["transfers"] == 1 and stats["ndf-cad"]["per_transfer_mean"] > 0
    assert runner.demo(sm) is runner.demo(sm)  # encoded once per surface
    assert not NdfRunner(None, cfg).runs_row("mugs-handle")
    again = NdfRunner(runner.net, cfg)  # one method alone gives what transfer gave for it
    one = again.transfer_one(ws, sm, "mug_test_000", scan, T_W_O, 5, 0.05, "ndf-cad")
    np.testing.assert_allclose(one.T_world_grasp, out[1].T_world_grasp)
    with pytest.raises(ValueError, match="allowed"):
        again.transfer_one(ws, sm, "mug_test_000", scan, T_W_O, 5, 0.05, "ndf-scan")
    # Table 2's registry: both NDF methods, sharing the worker's runner, from the case's seed
    config = SimpleNamespace(ndf=SimpleNamespace(transfer=cfg))
    with pytest.raises(NdfMissingError, match="stage train_ndf"):
        METHODS["ndf"](Context(sm, TransferConfig(), 0.05, ws, config))
    ctx = Context(sm, TransferConfig(seed=0), 0.05, ws, config)
    ctx.cache["ndf"] = NdfRunner(runner.net, cfg)
    fns = {m: METHODS[m](ctx) for m in ("ndf", "ndf-cad")}
    T_W_E0 = T_W_O @ T_O_G
    case = Case("mug_test_000", 0.0, scan, T_W_O, T_W_E0, T_W_E0, seed=5)
    got = {m: fn(case) for m, fn in fns.items()}
    assert [r.method for r in got.values()] == ["ndf", "ndf-cad"]
    # Table 2's protocol: NDF starts from ours' candidates around the expert grasp at yaw 0
    starts = candidate_grasps(sm, case_candidates(ctx, case)[0])
    assert len(starts) == ctx.cfg.precision.candidates.n_per_base
    for m, r in got.items():
        assert r.extra["starts"] == len(starts)
        ref = NdfRunner(runner.net, cfg).transfer_one(ws, sm, "mug_test_000", scan, T_W_O, 5, 0.05, m, starts)
        np.testing.assert_allclose(r.T_world_grasp, ref.T_world_grasp)
