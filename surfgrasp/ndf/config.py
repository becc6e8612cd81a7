"""Typed configuration of the NDF baseline (group `ndf`; docs/ndf.md). No torch import.

Lengths are metres unless a name says ``_units``: a cloud is centred on its mean and
multiplied by ``model.units_per_m``, so model units are a fixed multiple of metres (NDF
is not scale-invariant; the training mugs' size range is what it knows).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from surfgrasp.config.ranges import at_least, finite, nonneg, positive, ranged


class CloudSampling(str, Enum):
    """How a surface cloud is cut down to the encoder's input size (``cloud_points``)."""

    random = "random"  # uniform random points (NDF)
    fps = "fps"  # farthest-point sampling from a random start: a near-even spread over the surface


@dataclass
class NdfModelConfig:
    """The occupancy network: VN-PointNet encoder, MLP decoder on invariant features."""

    latent_channels: int = at_least(1, 32)  # C: the latent is C vectors in R^3 (NDF's release: 256)
    encoder_hidden: int = at_least(1, 32)  # VN channels of the per-point layers
    encoder_layers: int = nonneg(3)  # VN linear + VN-ReLU blocks after the input layer
    encoder_knn: int = at_least(1, 16)  # neighbours of the input layer's edge convolution
    decoder_hidden: int = at_least(1, 64)  # width of every decoder layer
    decoder_layers: int = at_least(1, 4)  # hidden layers; the descriptor concatenates all of them
    units_per_m: float = positive(10.0)  # model units per metre (a 4 cm mug radius is 0.4 units)
    # VN-LeakyReLU: share of the component along the learned direction kept
    negative_slope: float = ranged(0.2, ge=0, lt=1)
    # How an input cloud is cut to the encoder's size, in training and whenever the model
    # encodes a cloud (it is the model's, like units_per_m): random (NDF's release) or fps,
    # farthest-point subsamples. A latent is a mean over the input points, and a random
    # subsample's latent is mostly sampling noise (docs/ndf.md).
    cloud_sampling: CloudSampling = CloudSampling.random


@dataclass
class NdfTrainConfig:
    """Stage `train_ndf`: occupancy auto-encoder on randomly rotated clouds."""

    seed: int = nonneg()
    families: list[str] = field(default_factory=lambda: ["mug"])  # train-split objects of these families
    # procedural mugs generated (and labelled) inside the stage on top of those
    extra_shapes: int = nonneg(0)
    val_shapes: int = at_least(1, 4)  # procedural mugs never trained on, for the occupancy IoU
    # labelled query points kept per shape (SDF samples or generated)
    samples_per_shape: int = at_least(1, 20000)
    steps: int = at_least(1, 1000)
    batch_shapes: int = at_least(1, 8)
    cloud_points: int = at_least(1, 512)  # surface points per input cloud (resampled every step)
    # cloud_sampling fps: the farthest-point subsamples made per shape, one drawn every step
    fps_pool: int = at_least(1, 16)
    query_points: int = at_least(1, 1024)  # labelled query points per shape per step
    lr: float = positive(1e-3)
    # Occupied where sdf < this [m]: a mug's 3-5 mm walls are a thin target for a few CPU
    # minutes of training; a small margin thickens it (0: the solid, as NDF).
    occupancy_margin_m: float = nonneg(0.0)
    # input and queries scaled by U(1 - j, 1 + j) each step (size augmentation)
    scale_jitter: float = ranged(0.0, ge=0, lt=1)
    checkpoint_every: int = at_least(1, 200)
    log_every: int = at_least(1, 50)
    val_every: int = at_least(1, 250)  # steps between val IoU evaluations (and trace snapshots)
    val_rotations: int = at_least(1, 2)  # random rotations per val shape
    torch_threads: int = nonneg(0)  # torch CPU threads (0: the cores available, surfgrasp/threads.py)


@dataclass
class NdfTransferConfig:
    """NDF grasp transfer: the demo's query points, the pose optimisation."""

    seed: int = nonneg()
    # the Table 3 rows NDF runs on
    rows: list[str] = field(default_factory=lambda: ["mugs-handle", "mugs-rim"])
    # stage transfer: NDF on each object's first this many scanned yaws (0: all); Table 2
    # (stage precision) runs it at every yaw perturbation regardless
    scan_yaws: int = nonneg(0)
    query_points: int = at_least(1, 500)  # points around the gripper at the demonstrated grasp
    # The points fill a box in the gripper frame G (half extents x, y, z) centred at
    # ``query_center_m``: the fingers' span around the pads, where the grasped part must be.
    query_half_extent_m: list[float] = positive(factory=lambda: [0.02, 0.045, 0.03])
    query_center_m: list[float] = finite(factory=lambda: [0.0, 0.0, -0.01])
    # random initial poses (NDF: 10), optimised in one batch; Table 2 (stage precision) starts
    # instead from the candidates around the expert grasp that ours gets (the paper's protocol)
    starts: int = at_least(1, 10)
    steps: int = nonneg(300)
    lr: float = positive(0.01)  # Adam on axis-angle and translation [units] (NDF: 1e-2)
    init_translation_std_m: float = nonneg(0.02)  # starts' translation: the cloud's mean plus this noise
    demo_points: int = at_least(1, 2000)  # anchor cloud points encoded for the demonstration
    cad_points: int = at_least(1, 2000)  # points sampled from the mesh for `ndf-cad`
    # Every cloud is encoded as the mean latent of ``encode_repeats`` subsamples of
    # ``encode_points`` points, drawn as in training (the model's cloud_sampling; conf:
    # ndf.train.cloud_points): the density the encoder was trained on; 0 encodes the whole
    # cloud at once.
    encode_points: int = nonneg(512)
    encode_repeats: int = at_least(1, 8)


@dataclass
class NdfConfig:
    """Group `ndf`."""

    model: NdfModelConfig = field(default_factory=NdfModelConfig)
    train: NdfTrainConfig = field(default_factory=NdfTrainConfig)
    transfer: NdfTransferConfig = field(default_factory=NdfTransferConfig)
