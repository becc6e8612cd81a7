# @package _global_
# The default run: CPU-sized, the whole pipeline finishes on 2 cores.
data:
  prepare:
    # Table 2/3 test sets at the paper's sizes (16 mugs);
    # val: 6 per family, where the transfer settings are chosen (stage `tune`).
    counts:
      mug: {train: 12, val: 6, test: 16}
      bowl: {train: 0, val: 6, test: 65}
      bottle: {train: 0, val: 6, test: 35}
      can: {train: 0, val: 6, test: 16}
      box: {train: 0, val: 6, test: 16}
      bag: {train: 0, val: 6, test: 23}
      headphones: {train: 0, val: 6, test: 22}
      prim_cylinder: {train: 8, val: 0, test: 0}
      prim_cuboid: {train: 8, val: 0, test: 0}
      # cups and pitchers: the mug generator at about half and twice a mug's size; their train
      # objects widen the handle and rim models' training set (conf/train/default.yaml)
      cup: {train: 3, val: 6, test: 12}
      pitcher: {train: 3, val: 6, test: 12}
  sdf:
    num_samples: 100000
tune:  # the val pass at every scanned yaw, as test is scored: 18 trials per row, not 6. At one yaw
  # a choice moved on a trial or two (the handle's sphere radius); the grid costs about 500 s
  yaws: 0
align:  # Table 1 on 2 cores: 3 categories x 1 repetition, about 1 minute each
  shapes_per_category: 6
  repeats: 1
  max_samples_per_shape: 10000
  grid_resolution: 64
  loop: {total_steps: 800, batch_shapes: 6, samples_per_shape: 700}
ndf:  # the NDF baseline on 2 cores: training about 1.5 minutes, about 1.3 s per transfer (docs/ndf.md)
  train:
    extra_shapes: 12           # procedural mugs generated and labelled in the stage, on top of the 12 train mugs
    val_shapes: 4
    samples_per_shape: 10000
    steps: 1600  # chosen on val within the 5-minute budget: IoU 0.74 at 800, 0.79 at 1600 (docs/ndf.md)
    batch_shapes: 8
    cloud_points: 256  # farthest-point subsamples (ndf.model.cloud_sampling)
    query_points: 1024
    occupancy_margin_m: 0.004  # walls thickened by 4 mm: the 3-5 mm walls are a thin target for a CPU model
    checkpoint_every: 200
    val_every: 200
    # 2 threads: the stage runs alone, and a step took 53 ms on 2 threads vs 85 ms on 1. On a
    # machine with another busy process, 2 threads took 160-240 ms vs 93 ms: set 1 there.
    torch_threads: 2
  transfer:
    query_points: 200
    steps: 300  # NDF's few hundred; on val 100 steps lost the handle at 30-40 deg (docs/ndf.md)
    starts: 10
    scan_yaws: 1  # Table 3: NDF on each mug's first yaw (n = 16 per row); Table 2 runs it at every yaw
