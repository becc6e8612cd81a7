"""Typed configuration of the NDF baseline (group `ndf`; docs/ndf.md). No torch import.

Lengths are metres unless a name says ``_units``: a cloud is centred on its mean and
multiplied by ``model.units_per_m``, so model units are a fixed multiple of metres (NDF
is not scale-invariant; the training mugs' size range is what it knows).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import MISSING


@dataclass
class NdfModelConfig:
    """The occupancy network: VN-PointNet encoder, MLP decoder on invariant features."""

    latent_channels: int = 32  # C: the latent is C vectors in R^3 (NDF's release: 256)
    encoder_hidden: int = 32  # VN channels of the per-point layers
    encoder_layers: int = 3  # VN linear + VN-ReLU blocks after the input layer
    encoder_knn: int = 16  # neighbours of the input layer's edge convolution
    decoder_hidden: int = 64  # width of every decoder layer
    decoder_layers: int = 4  # hidden layers; the descriptor concatenates all of them
    units_per_m: float = 10.0  # model units per metre (a 4 cm mug radius is 0.4 units)
    negative_slope: float = 0.2  # VN-LeakyReLU: share of the component along the learned direction kept


@dataclass
class NdfTrainConfig:
    """Stage `train_ndf`: occupancy auto-encoder on randomly rotated clouds."""

    seed: int = MISSING
    families: list[str] = field(default_factory=lambda: ["mug"])  # train-split objects of these families
    extra_shapes: int = 0  # procedural mugs generated (and labelled) inside the stage on top of those
    val_shapes: int = 4  # procedural mugs never trained on, for the occupancy IoU
    samples_per_shape: int = 20000  # labelled query points kept per shape (SDF samples or generated)
    steps: int = 1000
    batch_shapes: int = 8
    cloud_points: int = 512  # surface points per input cloud (resampled every step)
    query_points: int = 1024  # labelled query points per shape per step
    lr: float = 1e-3
    # Occupied where sdf < this [m]: a mug's 3-5 mm walls are a thin target for a few CPU
    # minutes of training; a small margin thickens it (0: the solid, as NDF).
    occupancy_margin_m: float = 0.0
    scale_jitter: float = 0.0  # input and queries scaled by U(1 - j, 1 + j) each step (size augmentation)
    checkpoint_every: int = 200
    log_every: int = 50
    val_every: int = 250  # steps between val IoU evaluations (and trace snapshots)
    val_rotations: int = 2  # random rotations per val shape
    torch_threads: int = 0  # torch CPU threads (0: torch's default)


@dataclass
class NdfTransferConfig:
    """NDF grasp transfer: the demo's query points, the pose optimisation."""

    seed: int = MISSING
    rows: list[str] = field(default_factory=lambda: ["mugs-handle", "mugs-rim"])  # Table 3 rows NDF runs on
    query_points: int = 500  # points around the gripper at the demonstrated grasp
    # The points fill a box in the gripper frame G (half extents x, y, z) centred at
    # ``query_center_m``: the fingers' span around the pads, where the grasped part must be.
    query_half_extent_m: list[float] = field(default_factory=lambda: [0.02, 0.045, 0.03])
    query_center_m: list[float] = field(default_factory=lambda: [0.0, 0.0, -0.01])
    starts: int = 10  # random initial poses (NDF: 10), optimised in one batch
    steps: int = 300
    lr: float = 0.01  # Adam on axis-angle and translation [units] (NDF: 1e-2)
    init_translation_std_m: float = 0.02  # starts' translation: the cloud's mean plus this noise
    demo_points: int = 2000  # anchor cloud points encoded for the demonstration
    cad_points: int = 2000  # points sampled from the mesh for `ndf-cad`
    max_cloud_points: int = 2000  # larger clouds are subsampled before encoding


@dataclass
class NdfConfig:
    """Group `ndf`."""

    model: NdfModelConfig = field(default_factory=NdfModelConfig)
    train: NdfTrainConfig = field(default_factory=NdfTrainConfig)
    transfer: NdfTransferConfig = field(default_factory=NdfTransferConfig)
