# Stage align: whole-object self-alignment, the paper's Table 1 (docs/align.md).
# Objects are normalised to the unit sphere; lengths below are unit-sphere units.
defaults:
  - /train/loop@loop: default
  - _self_

seed: ${seed}
# Mugs (handle: not symmetric), bags (handle arc) and bottles (revolved, varied profiles):
# procedural stand-ins for the paper's mugs, chairs, planes and cars.
categories: [mug, bag, bottle]
shapes_per_category: 64  # paper: 64 shapes per category; experiments shrink it
repeats: 5  # paper: five repetitions
max_angle_deg: 45.0
max_translation: 0.2
max_samples_per_shape: 30000
grid_resolution: 128
grid_half_extent: 1.1  # aligned objects fill the unit sphere; 10 % for residual misalignment
# Samples cover the unit sphere + data.sdf.uniform_padding (10 %); between that and the
# training sphere (1.3) the SDF is unconstrained and grew spurious shells on demo bottles
# and bags (Chamfer 16-31 with a cut at 1.3, 0.2-0.4 with 1.05, same model).
recon_radius: 1.05
# Threads of this stage's torch ops: small per-step work on a shared 2-core machine runs
# several times faster on 1 thread than on 2 (measured: 0.2 vs 1.6 s per step under load).
torch_threads: 1
# Trainings at the same time (worker processes): one per category of the demo; on 2 cores the
# three finish in about 1.5x the time of one. Results do not depend on it.
processes: 3
chamfer_points: 10000  # paper: two-way Chamfer on 10,000 points
saved_meshes: 3
snapshots: 6
log_every: 10

loop:
  # The sphere holds the whole perturbed object (radius <= 1 + max_translation), so it
  # never cuts: this experiment is about alignment, not local surfaces.
  sphere_radius: 1.3
  fix_scale: true  # Table 1: scale codes fixed
  loss:
    trans_margin: 0.5  # perturbations stay below it, so translation is free
    # DeepSDF's clamp for whole objects in unit-sphere units (release 0.5 is for local cuts).
    clamp_delta: 0.1
  # Whole objects move up to 45 deg, far more than local cuts, in few CPU steps: pose lr
  # 1e-2 and network lr 1e-3 (the paper's) undid the demo mugs' rotations to < 1 deg in
  # ~500 steps (docs/align.md); codes stay at the release's 1e-4 so they absorb less pose.
  lr_net: 0.001
  lr_codes: 0.0001
  lr_pose: 0.01
  checkpoint_every: 0
