"""Typed configuration of training and fitting (no torch import).

Values live in conf/train/, conf/align/ and conf/transfer/; these dataclasses only give
them types and defaults for library callers. Lengths are in model units. Kept apart from
the loops so that the config schema, and with it every stage, does not import torch.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from surfgrasp.config.ranges import at_least, fraction, nonneg, positive


@dataclass
class LossWeights:
    """The auto-decoder loss shared by training and fitting:
    ``w_sdf L1(clamp(pred), clamp(target)) + w_code mean(z^2) + w_trans relu(|t| - trans_margin)^2``."""

    clamp_delta: float = positive(0.5)
    """SDF (distance) clamp before the L1 (release: 0.5)."""
    sdf_scale_correction: bool = True
    """Divide the predicted SDF by the cube root of prod(C) so it is in the units of the frame the
    samples are given in (D in training, the candidate frame in fitting; release: False)."""
    w_sdf: float = nonneg(3e3)
    """w1 (paper)."""
    w_code: float = nonneg(1e4)
    """w2 on mean(z^2) (paper weight, release form)."""
    w_trans: float = nonneg(1e2)
    """w3 on the translation beyond ``trans_margin`` (paper)."""
    trans_margin: float = nonneg(0.5)
    """Translation norm below which beta's t is free (release: 0.5)."""


@dataclass
class TrainConfig:
    """Training loop of one surface model (lengths in model units)."""

    total_steps: int = at_least(1, 2000)
    """Optimiser steps; progress p = step / total_steps drives the band window."""
    max_steps: int = nonneg(0)
    """Stop after this many steps (0: run to total_steps); resume continues later."""
    batch_shapes: int = at_least(1, 8)
    """Shapes per step (release: 16)."""
    samples_per_shape: int = at_least(1, 1000)
    """Samples drawn per shape per step (release: 2000)."""
    frac_surface: float = fraction(0.5)
    """Fraction of on-surface samples (sdf 0) per shape (release: 1/2)."""
    frac_positive: float = fraction(0.25)
    """Fraction of positive (outside) samples; the rest are negative (release: 1/4)."""
    sphere_radius: float = positive(0.5)
    """Radius r of the sampling sphere around A's origin (release: 0.5)."""
    reselect_every: int = nonneg(0)
    """Steps between sphere re-selections; 0 = once per epoch (release), 1 = every step."""
    loss: LossWeights = field(default_factory=LossWeights)
    """The SDF term and the code and translation regularisers."""
    lr_net: float = nonneg(1e-4)
    """Adam lr of the networks (release: 1e-4)."""
    lr_codes: float = nonneg(1e-4)
    """Adam lr of the shape codes (release: 1e-4)."""
    lr_pose: float = nonneg(1e-3)
    """Adam lr of the pose and scale codes (release: 1e-3)."""
    code_std: float = nonneg(0.01)
    """Initial shape-code std (release: 0.01)."""
    fix_pose: bool = False
    """Freeze beta (cylinder model: grasps pre-aligned)."""
    fix_scale: bool = False
    """Freeze C (whole-object alignment experiment)."""
    anchor: int = at_least(-1, 0)
    """Index of the anchor shape whose H stays the identity; -1 for none."""
    checkpoint_every: int = nonneg(0)
    """Steps between checkpoints (0: only at the end, when a directory is given)."""
    keep_checkpoints: int = at_least(1, 2)
    """Newest checkpoints kept on disk."""
    snapshot_every: int = nonneg(0)
    """Steps between ``on_snapshot`` calls (0: never)."""
    progress_bar: bool = True
    """Show a tqdm bar."""


class ScalePrior(str, Enum):
    """The centre of the fit's scale prior (``FitConfig.scale_prior``)."""

    anchor = "anchor"
    measured = "measured"


@dataclass
class FitConfig:
    """Fitting (inference) of candidates; lengths in model units."""

    steps: int = nonneg(100)
    """Adam steps (release: about 100)."""
    lr: float = nonneg(1e-2)
    """Adam lr for shape, pose and scale codes (release: 1e-2)."""
    n_surface: int = at_least(1, 128)
    """Observed points per candidate per step, a random subset of those in the sphere (cost is
    linear in n_surface + n_free: 256 in all keeps 12 candidates near 2 s on 2 CPU cores)."""
    n_free: int = nonneg(128)
    """Free-space points per candidate per step, a random subset of those in the sphere."""
    n_free_pool: int = nonneg(8192)
    """Uniform points drawn once in the padded bounding box of the cloud."""
    bbox_pad: float = nonneg(0.1)
    """Padding of the cloud's bounding box for the uniform points."""
    n_free_ball: int = nonneg(0)
    """Uniform points drawn once in a ball around each candidate's initial origin (the same
    points in every candidate's frame), added to that candidate's free-space pool. The
    bounding-box pool leaves a sphere that reaches out of the cloud's box nearly empty of
    free points, so a model surface hallucinated there costs nothing and a candidate over
    empty space can win with a low error (0: bounding-box pool only)."""
    free_ball_factor: float = positive(1.5)
    """Radius of that ball relative to ``sphere_radius`` (room for the sphere to move)."""
    reselect_every: int = nonneg(10)
    """Steps between re-picking each candidate's points in its current sphere (0: once)."""
    sphere_radius: float = positive(0.5)
    """Radius r of the sphere around A's origin where the loss counts (release: 0.5)."""
    loss: LossWeights = field(default_factory=LossWeights)
    """The SDF term and the code and translation regularisers, as in training."""
    w_scale: float = nonneg(2.5e2)
    """w4 on the scale code's squared relative distance to its prior centre, ||C / C_p - 1||^2
    (paper: C_p = 1, ||C - 1||^2; ``scale_prior``)."""
    scale_prior: ScalePrior = ScalePrior.anchor
    """Where each candidate's scale code C starts and what ``w_scale`` pulls it towards:
    ``anchor``, C_p = 1, the surface as large as on the anchor (paper); ``measured``,
    C_p = 1 / s with s the cloud's size relative to the anchor's (the cube root of
    radial^2 x height, the ratios that place the candidates), so that a surface twice the
    anchor's (a pitcher's handle) need not be fitted against the pull to the anchor's size.
    Stage `tune` chooses it per surface on val."""
    fix_scale: bool = False
    """Keep C at its initial value. A free anisotropic C can trade off against rotation
    about directions in which the surface is nearly symmetric (a torus arc's axis)."""
    min_inside: int = nonneg(32)
    """Candidates with fewer samples inside the sphere get an infinite error."""
    min_surface_inside: int = nonneg(16)
    """... and so do those with fewer points of the cloud among them (at most ``n_surface``):
    a sphere with only free space in it fits nothing the camera saw (0: no such check)."""
    prune_after: int = nonneg(0)
    """Successive halving: after this many steps only the ``prune_keep`` candidates with the
    lowest loss go on (0: never prune). The cost then barely grows with the candidate count."""
    prune_keep: int = at_least(1, 2)
    """Candidates kept after pruning; the pruned ones get an infinite error."""


@dataclass
class PerturbConfig:
    """Initial perturbation of base frames into candidates (release: 16, 0.2, [0.5, 2], flip)."""

    n_per_base: int = at_least(1, 1)
    """Candidates drawn per base frame."""
    se3_std: float = nonneg(0.0)
    """Std of the se(3) noise per twist dimension (release: 0.2)."""
    scale_min: float = positive(1.0)
    """Lower bound of the uniform initial scale code (release: 0.5)."""
    scale_max: float = positive(1.0)
    """Upper bound of the uniform initial scale code (release: 2.0)."""
    isotropic_scale: bool = True
    """One scale for all three axes."""
    add_flip: bool = False
    """Also add every candidate rotated 180 deg about its x axis (release: True)."""
