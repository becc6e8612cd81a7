"""Typed configuration of the local-surface model (group `model`; no torch import).

Values live in conf/model/; these dataclasses only give them types and defaults for
library callers. Kept apart from the networks so that the config schema, and with it every
stage, does not import torch: editing the model reruns training and what follows only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from surfgrasp.config.ranges import at_least, fraction, nonneg

HYPER_MODES = ("full", "film", "lowrank")


@dataclass
class EncodingConfig:
    """Positional encoding of the SDF-Net input."""

    n_freqs: int = nonneg(5)
    """L: number of frequency bands 2^0 .. 2^(L-1) (release: 5)."""
    window_start: float = fraction(0.1)
    """Training progress at which band 0 starts to fade in (release: 0.1)."""
    window_end: float = fraction(0.5)
    """Training progress at which all bands are fully on (release: 0.5)."""


@dataclass
class HyperConfig:
    """Hyper-Net structure."""

    mode: str = "film"
    """One of "full" (release, ~53 M params at width 256), "film", "lowrank"."""
    hidden: int = at_least(1, 256)
    """Width of each predicting MLP's hidden layers (release: 256)."""
    hidden_layers: int = nonneg(1)
    """Number of hidden layers of each predicting MLP (release: 1)."""
    rank: int = at_least(1, 4)
    """k of the per-shape low-rank weight update ("lowrank" mode only)."""


@dataclass
class ModelConfig:
    """Size of the local-surface model. Defaults are the cheap "demo" size."""

    code_dim: int = at_least(1, 64)
    """Shape-code size (release: 128)."""
    hidden: int = at_least(1, 128)
    """SDF-Net width (release: 256)."""
    n_layers: int = at_least(2, 5)
    """Linear layers of the SDF-Net: in->h, (n-2) x h->h, h->1 (release: 5)."""
    encoding: EncodingConfig = field(default_factory=EncodingConfig)
    hyper: HyperConfig = field(default_factory=HyperConfig)


def paper_model_config() -> ModelConfig:
    """The release's size: width 256, code 128, every SDF-Net parameter predicted."""
    return ModelConfig(code_dim=128, hidden=256, hyper=HyperConfig(mode="full", hidden=256))
