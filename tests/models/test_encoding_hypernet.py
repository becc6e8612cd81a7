"""Positional encoding window, Hyper-Net output shapes, model API."""

import dataclasses

import pytest
import torch

from surfgrasp.models.config import HYPER_MODES, EncodingConfig, HyperConfig, ModelConfig, paper_model_config
from surfgrasp.models.encoding import band_weights, encoded_dim, positional_encoding
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.models.sdf_net import LayerParams, layer_dims


def test_band_weights_window():
    L, s, e = 5, 0.1, 0.5
    assert torch.all(band_weights(0.0, L, s, e) == 0) and torch.all(band_weights(0.1, L, s, e) == 0)
    assert torch.all(band_weights(0.5, L, s, e) == 1) and torch.all(band_weights(1.0, L, s, e) == 1)
    assert torch.all(band_weights(None, L, s, e) == 1)
    ps = torch.linspace(0, 1, 101)
    W = torch.stack([band_weights(float(p), L, s, e) for p in ps])
    assert torch.all(W[1:] >= W[:-1])  # monotone in progress
    assert torch.all(W[:, :-1] >= W[:, 1:])  # coarse bands open first


def test_encoding_layout_and_raw_input_kept():
    cfg = EncodingConfig()
    x = torch.rand(2, 7, 3)
    full = positional_encoding(x, cfg)
    assert full.shape == (2, 7, 33) == (2, 7, encoded_dim(3, 5))
    assert torch.allclose(full[..., :3], x)
    assert torch.allclose(full[..., 3:6], torch.sin(torch.pi * x))
    assert torch.allclose(full[..., 6:9], torch.cos(torch.pi * x))
    masked = positional_encoding(x, cfg, progress=0.0)
    assert torch.allclose(masked[..., :3], x) and torch.all(masked[..., 3:] == 0)


@pytest.mark.parametrize("mode", HYPER_MODES)
def test_hypernet_shapes(mode):
    cfg = ModelConfig(code_dim=16, hidden=32, hyper=HyperConfig(mode=mode, hidden=24, rank=3))
    model = LocalSurfaceModel(cfg, torch.Generator().manual_seed(0))
    z = torch.randn(4, 16)
    params = model.decode_code(z)
    dims = layer_dims(33, 32, 5)
    assert len(params) == len(dims) == 5
    for p, (i, o) in zip(params, dims):
        if mode == "full":
            assert p.weight.shape == (4, i, o) and p.bias.shape == (4, o)
        else:
            assert p.weight.shape == (i, o)
        if mode == "film":
            assert p.scale.shape == p.shift.shape == (4, o)
        if mode == "lowrank":
            assert p.u.shape == (4, i, 3) and p.v.shape == (4, 3, o) and p.bias.shape == (4, o)
    sdf = model.query(params, torch.rand(4, 11, 3), progress=0.3)
    assert sdf.shape == (4, 11) and torch.isfinite(sdf).all()
    sdf.sum().backward()
    assert z.grad is None  # z was not a leaf requiring grad; network grads flow instead
    assert any(p.grad is not None for p in model.parameters())


@pytest.mark.parametrize("mode", HYPER_MODES)
def test_code_changes_output(mode):
    model = LocalSurfaceModel(ModelConfig(code_dim=8, hidden=32, hyper=HyperConfig(mode=mode, hidden=16)))
    x = torch.rand(1, 50, 3).expand(2, 50, 3)
    z = torch.stack((torch.zeros(8), torch.ones(8)))
    out = model(z, x)
    assert not torch.allclose(out[0], out[1])


def test_paper_size_parameter_count():
    cfg = paper_model_config()
    # Count without allocating: 9 MLPs of 128 -> 256 -> numel.
    dims = layer_dims(encoded_dim(3, cfg.encoding.n_freqs), cfg.hidden, cfg.n_layers)
    numels = [i * o for i, o in dims] + [o for _, o in dims]
    n = sum(cfg.code_dim * 256 + 256 + 257 * k for k in numels)
    assert 50e6 < n < 56e6  # docs/method.md#the-model: 53.4 M


def test_config_is_plain_dataclass():
    d = dataclasses.asdict(ModelConfig())
    assert d["hyper"]["mode"] in HYPER_MODES and d["encoding"]["n_freqs"] == 5


@pytest.mark.parametrize(
    "half",
    [
        {"u": torch.zeros(1, 3, 2)},
        {"v": torch.zeros(1, 2, 4)},
        {"scale": torch.zeros(1, 4)},
        {"shift": torch.zeros(1, 4)},
    ],
)
def test_layer_params_reject_half_a_modulation(half):
    with pytest.raises(ValueError, match="come in pairs"):
        LayerParams(weight=torch.zeros(3, 4), bias=torch.zeros(4), **half)


@pytest.mark.parametrize("train_weight", [True, False])
def test_film_layer_value_and_gradients_are_the_same_whether_the_gain_is_folded(train_weight):
    """With a trained shared weight apply_layer folds the FiLM gain into per-shape weights
    (docs/method.md); with a frozen one (fitting) it modulates the output. Both are
    (x W + b)(1 + s) + t, in value and in every gradient."""
    from surfgrasp.models.sdf_net import apply_layer

    g = torch.Generator().manual_seed(3)
    leaves = [torch.randn(*shape, generator=g) for shape in ((3, 50, 4), (4, 6), (6,), (3, 6), (3, 6))]
    got = [t.clone().requires_grad_(True) for t in leaves]
    ref = [t.clone().requires_grad_(True) for t in leaves]
    for t in (got[1], got[2], ref[1], ref[2]):
        t.requires_grad_(train_weight)
    x, W, b, s, t = got
    y = apply_layer(x, LayerParams(weight=W, bias=b, scale=s, shift=t))
    xr, Wr, br, sr, tr = ref
    y_ref = (xr @ Wr + br) * (1 + sr[:, None]) + tr[:, None]
    torch.testing.assert_close(y, y_ref, atol=1e-5, rtol=1e-5)
    w = torch.randn(y.shape, generator=g)
    (y * w).sum().backward()
    (y_ref * w).sum().backward()
    for a, r in zip(got, ref):
        assert (a.grad is None) == (r.grad is None)
        if a.grad is not None:
            torch.testing.assert_close(a.grad, r.grad, atol=1e-4, rtol=1e-5)


def test_film_layer_is_the_modulated_linear_layer_and_inference_encoding_is_unweighted():
    """apply_layer folds the bias into the FiLM shift: the same (x W + b)(1 + s) + t; the
    encoding at progress None equals the one with every band fully on."""
    from surfgrasp.models.sdf_net import apply_layer

    g = torch.Generator().manual_seed(2)
    x, W, b = torch.randn(3, 5, 4, generator=g), torch.randn(4, 6, generator=g), torch.randn(6, generator=g)
    s, t = torch.randn(3, 6, generator=g), torch.randn(3, 6, generator=g)
    y = apply_layer(x, LayerParams(weight=W, bias=b, scale=s, shift=t))
    assert torch.allclose(y, (x @ W + b) * (1 + s[:, None]) + t[:, None], atol=1e-5)
    cfg = ModelConfig().encoding
    pts = torch.rand(2, 9, 3, generator=g)
    assert torch.equal(positional_encoding(pts, cfg, None), positional_encoding(pts, cfg, 1.0))
