"""Training loop: sphere selection, sampling mix, smoke per mode, save/load, exact resume."""

import time

import numpy as np
import pytest
import torch

from surfgrasp.models.config import HYPER_MODES, HyperConfig, ModelConfig
from surfgrasp.models.io import load_codes, load_model, save_model
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.checkpoint import load_latest
from surfgrasp.training.config import TrainConfig
from surfgrasp.training.local_trainer import _Loop, train_local_surface
from surfgrasp.training.sampling import category_masks, draw_indices, split_counts
from surfgrasp.training.synthetic import random_rigid, sample_shapes


def tiny_model(mode="film", seed=0):
    cfg = ModelConfig(code_dim=4, hidden=16, hyper=HyperConfig(mode=mode, hidden=8, rank=2))
    return LocalSurfaceModel(cfg, torch.Generator().manual_seed(seed))


@pytest.fixture(scope="module")
def data():
    return sample_shapes(random_rigid(3, 0.1, 0.03, np.random.default_rng(0)), 600, seed=0)


def tiny_cfg(**kw):
    base = {
        "total_steps": 20,
        "batch_shapes": 2,
        "samples_per_shape": 64,
        "progress_bar": False,
        "lr_net": 1e-3,
    }
    return TrainConfig(**{**base, **kw})


def test_sphere_selection_follows_refinement(data):
    cfg = tiny_cfg(anchor=0)
    loop = _Loop(tiny_model(), data, cfg, torch.Generator().manual_seed(0), torch.device("cpu"))
    loop.reselect()
    before = loop.inside.clone()
    t = torch.tensor([0.3, 0.0, 0.0])
    with torch.no_grad():
        loop.codes.refine.beta[1, 3:] = t
        loop.codes.refine.beta[0, 3:] = t  # the anchor ignores its code
    loop.reselect()
    X = data.points
    # H = Trans(t): X_A = X_D + t, so the sphere is centred at -t in D.
    assert torch.equal(loop.inside[1], (X[1] + t).norm(dim=-1) <= cfg.sphere_radius)
    assert torch.equal(loop.inside[0], before[0]) and torch.equal(loop.inside[2], before[2])
    assert not torch.equal(loop.inside[1], before[1])
    assert X[1][loop.inside[1], 0].mean() < X[1][before[1], 0].mean()  # moved toward -x


def test_draw_mix_and_inside_only(data):
    masks = category_masks(data)
    inside = data.points.norm(dim=-1) <= 0.5
    counts = split_counts(100, 0.5, 0.25)
    assert counts == (50, 25, 25)
    sel = draw_indices(
        inside, masks, counts, torch.tensor([0, 2]), data.valid, torch.Generator().manual_seed(0)
    )
    assert sel.shape == (2, 100)
    for row, s in zip(sel, (0, 2)):
        assert inside[s, row].all()
        assert data.on_surface[s, row[:50]].all()
        assert (data.sdf[s, row[50:75]] > 0).all() and (data.sdf[s, row[75:]] <= 0).all()


@pytest.mark.parametrize("mode", HYPER_MODES)
@pytest.mark.parametrize("fix_pose,fix_scale", [(False, False), (True, False), (False, True)])
def test_smoke_every_mode(data, mode, fix_pose, fix_scale):
    seen = []
    res = train_local_surface(
        tiny_model(mode),
        data,
        tiny_cfg(total_steps=3, fix_pose=fix_pose, fix_scale=fix_scale),
        torch.Generator().manual_seed(0),
        on_step=lambda s, m: seen.append((s, m)),
    )
    assert [s for s, _ in seen] == [1, 2, 3] and np.isfinite(res.metrics["loss"])
    assert res.H.shape == (3, 4, 4) and torch.equal(res.H[0], torch.eye(4))
    if fix_pose:
        assert torch.all(res.beta == 0)
    if fix_scale:
        assert torch.all(res.scale == 1)


def test_save_load_identical_predictions(data, tmp_path):
    model = tiny_model("lowrank")
    res = train_local_surface(model, data, tiny_cfg(total_steps=5), torch.Generator().manual_seed(0))
    save_model(tmp_path, model, res.codes)
    model2, codes2 = load_model(tmp_path), load_codes(tmp_path)
    x = torch.rand(3, 40, 3)
    with torch.no_grad():
        assert torch.equal(model(res.shape_codes, x), model2(codes2.shape_codes, x))
        assert torch.equal(codes2.refine.H(), res.H)
    assert {p.suffix for p in tmp_path.iterdir()} == {".safetensors", ".json"}


class _Interrupt(Exception):
    pass


def _state(model, res):
    return [t.clone() for t in model.state_dict().values()] + [res.shape_codes, res.beta, res.scale]


@pytest.mark.parametrize("how", ["exception", "max_steps"])
def test_resume_is_bit_identical(data, tmp_path, how):
    cfg = tiny_cfg(total_steps=20, checkpoint_every=5, reselect_every=3, lr_pose=1e-2)
    ref_model = tiny_model()
    ref = train_local_surface(ref_model, data, cfg, torch.Generator().manual_seed(7))
    d = tmp_path / "ck"

    def boom(step, metrics):
        if step == 12:
            raise _Interrupt

    if how == "exception":
        with pytest.raises(_Interrupt):
            train_local_surface(
                tiny_model(), data, cfg, torch.Generator().manual_seed(7), checkpoint_dir=d, on_step=boom
            )
    else:
        part = tiny_cfg(total_steps=20, checkpoint_every=5, reselect_every=3, lr_pose=1e-2, max_steps=12)
        assert (
            train_local_surface(
                tiny_model(), data, part, torch.Generator().manual_seed(7), checkpoint_dir=d
            ).steps
            == 12
        )
    # A fresh process would rebuild everything from scratch, with another model seed even.
    model = tiny_model(seed=99)
    res = train_local_surface(
        model, data, cfg, torch.Generator().manual_seed(123), checkpoint_dir=d, resume=True
    )
    assert res.steps == 20
    for a, b in zip(_state(ref_model, ref), _state(model, res)):
        assert torch.equal(a, b)
    assert res.metrics == ref.metrics
    assert all(p.suffix in {".safetensors", ".json"} for p in d.iterdir())


def test_snapshot_hook(data):
    snaps = []
    train_local_surface(
        tiny_model(),
        data,
        tiny_cfg(total_steps=6, snapshot_every=3),
        torch.Generator().manual_seed(0),
        on_snapshot=lambda s, m, c: snaps.append((s, c.n)),
    )
    assert snaps == [(3, 3), (6, 3)]


def test_resuming_a_finished_or_interrupted_run_reports_the_same(data, tmp_path):
    """The last step's metrics and the caller's state (a snapshot history) travel with the
    checkpoints: resuming a finished run (no steps left) or an interrupted one reports what
    the uninterrupted run did."""
    cfg = tiny_cfg(total_steps=12, checkpoint_every=4, snapshot_every=3)

    def run(d, c, history, resume=False, model_seed=0):
        def hook(s, m, codes):
            history.append({"step": s, "h00": float(codes.refine.H()[1, 0, 0].detach())})

        return train_local_surface(
            tiny_model(seed=model_seed),
            data,
            c,
            torch.Generator().manual_seed(3),
            checkpoint_dir=d,
            resume=resume,
            on_snapshot=hook,
            state={"history": history},
        )

    ref_history: list = []
    ref = run(tmp_path / "a", cfg, ref_history)
    assert [h["step"] for h in ref_history] == [3, 6, 9, 12]
    again: list = []
    recorded = load_latest(tmp_path / "a").meta["scalars"]["train_wall_s"]
    t0 = time.perf_counter()
    done = run(tmp_path / "a", cfg, again, resume=True, model_seed=5)
    resume_s = time.perf_counter() - t0
    assert done.steps == 12 and done.metrics == ref.metrics and np.isfinite(done.metrics["loss"])
    assert again == ref_history
    # the training's wall time travels too: the last checkpoint's record plus the resume's own
    assert ref.resumed_at == 0 and done.resumed_at == 12
    assert 0.0 < recorded <= ref.wall_time_s
    assert recorded <= done.wall_time_s <= recorded + resume_s
    part_history: list = []
    run(
        tmp_path / "b",
        tiny_cfg(total_steps=12, checkpoint_every=4, snapshot_every=3, max_steps=7),
        part_history,
    )
    # continues from step 7 (saved on stopping): snapshots 3 and 6 come from the checkpoint
    resumed: list = []
    res = run(tmp_path / "b", cfg, resumed, resume=True, model_seed=5)
    assert res.metrics == ref.metrics and resumed == ref_history
    assert res.resumed_at == 7 and res.wall_time_s > 0.0
