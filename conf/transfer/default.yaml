# Grasp transfer (surfgrasp/transfer/config.py documents every field).
seed: 0
candidates:
  pattern: ring        # the demo frame around the vertical axis; `tune` chooses per row (choices.py)
  surface_band_m: 0.01
  count: 12            # paper: 12 candidate frames ...
  yaw_step_deg: 30.0   # ... 30 deg apart around the object
  yaw_offset_deg: 0.0
  scale_by_size: true
  size_quantile: 0.95
fit:
  steps: 100
  lr: 0.01
  n_surface: 128
  n_free: 128
  n_free_pool: 8192
  bbox_pad: 0.1
  n_free_ball: 1024    # free-space points in each candidate's own ball: a sphere over empty space is not free of charge
  free_ball_factor: 1.5
  reselect_every: 10
  sphere_radius: 0.5
  loss:  # as in training (train.surfaces.<s>.loop.loss)
    clamp_delta: 0.5
    sdf_scale_correction: true
    w_sdf: 3000.0
    w_code: 10000.0
    w_trans: 100.0
    trans_margin: 0.5
  w_scale: 250.0
  scale_prior: anchor  # scale codes start at / are pulled to the anchor's size (paper) or the cloud's measured size; `tune` chooses per surface
  fix_scale: false
  min_inside: 32
  min_surface_inside: 16  # ... and at least this many cloud points among them (a sphere of free space only fits nothing seen)
  prune_after: 10      # successive halving: 10 steps with all candidates ...
  prune_keep: 2        # ... then only the best 2 (cost nearly flat in the candidate count; tune tries 4)
max_fit_error: 0.05
# which kept candidate gives our grasp: best (the lowest fit error, as the paper) or feasible (the
# lowest among those that pass the checks below; none passes: the best); `tune` chooses per surface
select: best
# a grasp on the cloud (surfgrasp/transfer/feasibility.py): for select: feasible, --surface auto, the CLI
feasibility:
  min_pad_points: 3  # cloud points between the open pads, at least (fewer: closing on air)
  max_contact_points: 2  # cloud points in the open hand's swept volume, at most (scan noise)
  margin_m: 0.002  # the hand's boxes shrunk by this on every side (its meshes are rounder)
max_opening_m: 0.08
max_points: 200000
processes: 2  # stage transfer: one single-threaded worker per core (transfer/pool.py); results do not depend on it
batch_objects: 8  # clouds fitted in one optimisation (stages transfer, tune, auto): a step alone is mostly fixed cost, so 8 together cost about what 4-6 cost alone
trace_snapshots: 5
trace_surface_points: 600
# Table 3 rows. Each row's candidate pattern (the ring, or the object type's declared grasp
# location: data.prepare.grasp_locations) and each surface's sphere_radius / prune_keep are
# chosen on the val split by stage `tune` (conf/tune/, artifacts/tune/choices.json).
rows:
  mugs-handle: {families: [mug], surface: handle, group: "", expert: false}
  mugs-rim: {families: [mug], surface: rim, group: "", expert: false}
  bags-handle: {families: [bag], surface: handle, group: "", expert: false}
  bowls-rim: {families: [bowl], surface: rim, group: "", expert: false}
  headphones-rim: {families: [headphones], surface: rim, group: "", expert: false}
  bottles-cylinder: {families: [bottle], surface: cylinder, group: "", expert: false}
  boxes-cylinder: {families: [box], surface: cylinder, group: "", expert: false}
  cans-cylinder: {families: [can], surface: cylinder, group: "", expert: false}
  # not in the paper: the handle model on sizes below and above the mugs' (new instances)
  cups-handle: {families: [cup], surface: handle, group: "", expert: false}
  pitchers-handle: {families: [pitcher], surface: handle, group: "", expert: false}
  # not in the paper: the real development set (group real, data/real/README.md): its val
  # objects join stage tune's evidence like any row's, its test objects are reported;
  # `expert` also lifts each object's annotated grasp
  real-handle: {families: [mug, pitcher], surface: handle, group: real, expert: true}
  real-rim: {families: [mug, cup, bowl], surface: rim, group: real, expert: true}
  real-cylinder: {families: [bottle, can, box], surface: cylinder, group: real, expert: true}
opening:  # each method's own opening, except on these surfaces: read off the cloud (transfer/opening.py)
  surfaces: [cylinder]       # every method but NOCS; `tune` chooses it on ours' val trials
  nocs_surfaces: [cylinder]  # NOCS's own rule; `tune` chooses it on NOCS's val trials
  clearance_m: 0.007
  finger_half_width_m: 0.011
  finger_reach_m: 0.05
  pad_half_length_m: 0.009
  min_opening_m: 0.01
nocs:  # docs/baselines.md
  yaw_errors_deg: [0.0, 20.0, 40.0, 60.0, 80.0]
  representative_split: val   # one representative per family: its first val object, with its expert grasp
  representative_points: 20000  # area-weighted samples of its mesh: its canonical-frame cloud
  scan_yaws: 1  # NOCS on each object's first scanned yaw: n = objects per column, as in the paper (0: every yaw)
precision:  # Table 2 (surfgrasp/pipeline/precision.py, docs/baselines.md)
  surface: handle
  families: [mug]
  yaws_deg: [0.0, 10.0, 20.0, 30.0, 40.0]
  # ours: candidates around the expert grasp; ours-ring: the Table 3 ring; ndf / ndf-cad: the NDF
  # baseline on the scan / on mesh points at the true pose (docs/ndf.md)
  methods: [ours, ours-ring, naive, ndf, ndf-cad]
  candidates:  # ours: se(3) perturbations of the expert grasp's frame at yaw 0 (model units)
    n_per_base: 8        # the paper's timing uses 8 candidates
    se3_std: 0.2         # release: 0.2 per twist dimension
    scale_min: 0.5       # release: initial scale code uniform in [0.5, 2]
    scale_max: 2.0
    isotropic_scale: true
    add_flip: false      # the release's 180 deg flip about x would approach a handle from inside the cup
  timing_counts: [8, 12]
  timing_objects: 4      # objects timed per ring candidate count (0: all)
  pos_norm_cm: 0.0
  rot_norm_deg: 0.0
scene:  # a raw scene cloud or depth image: table plane, clusters, the object (perception/scene.py)
  voxel_m: 0.003
  plane_distance_m: 0.004  # RANSAC inlier band: a tabletop sensor's depth noise
  plane_iterations: 500
  max_tilt_deg: 30.0       # the table normal is within this of +z
  min_height_m: 0.006      # clusters start this far above the plane, so table noise bridges no objects
  base_height_m: 0.002     # the object's base down to this height is taken back after clustering
  cluster_eps_m: 0.012     # DBSCAN radius: above the point spacing, below the gap between objects
  cluster_min_points: 10
  min_object_points: 50
  seed: 0
