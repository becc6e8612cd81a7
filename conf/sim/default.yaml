# PyBullet scene (surfgrasp.sim.config.SimConfig) and the scanning camera (ScanConfig).
# Field docs: surfgrasp/sim/config.py. scan_seed drives the val/test objects' yaws and depth noise.
table_height_m: 0.0
table_half_extent_m: 0.5
table_thickness_m: 0.05
time_step_s: 0.004166666666666667
solver_iterations: 30
gravity_mps2: 9.81
# Physics as the world is (docs/method.md#evaluation): each trial's mass is the mesh's volume
# times a density drawn from its family's range, its friction drawn from object_friction,
# both seeded by the object and yaw (trial_seed) and recorded in artifacts/evaluate/trials.json.
object_mass_kg: 0.25  # a family without a material (a user's mesh in `surfgrasp try`)
materials:
  mug: {density_kg_m3: [2000.0, 2500.0]}  # stoneware and porcelain; the mesh is the walls: 0.3-0.5 kg
  cup: {density_kg_m3: [2000.0, 2500.0]}  # as mugs: 0.1-0.2 kg
  pitcher: {density_kg_m3: [900.0, 1400.0]}  # plastic jugs (PP to acrylic), empty: 0.35-0.85 kg
  bowl: {density_kg_m3: [2000.0, 2500.0]}  # ceramic: 0.2-0.5 kg
  bottle: {density_kg_m3: [300.0, 1000.0]}  # closed over its contents, part to fully filled: up to 0.6 kg
  can: {density_kg_m3: [500.0, 1050.0]}  # a filled 330 ml can is about 1000 kg/m^3 overall
  box: {density_kg_m3: [100.0, 500.0]}  # cartons and packets with contents: 0.05-0.45 kg
  bag: {density_kg_m3: [50.0, 150.0]}  # a bag's closed volume with its contents: 0.2-1.1 kg
  headphones: {density_kg_m3: [1100.0, 1600.0]}  # plastic with metal parts: 0.15-0.25 kg
weigh_by_material: true
object_friction: [0.3, 0.7]  # against the 1.0 pads: glazed ceramic, glass, coated card, plastic
object_spinning_friction: 0.003
object_rolling_friction: 0.0001
object_linear_damping: 0.1
object_angular_damping: 0.1
table_lateral_friction: 0.5
finger_lateral_friction: 1.0
finger_spinning_friction: 0.005  # (2/3) mu a of a 2 cm pad; panda.urdf: 0.1
drop_height_m: 0.003
placement_jitter_m: 0.0
settle_max_steps: 240
settle_lin_vel_mps: 0.002
settle_ang_vel_rps: 0.02
hand_max_force_n: 300.0
gripper_force_n: 35.0  # per finger: the Panda hand's rated continuous force is 70 N
finger_speed_mps: 0.1
finger_open_margin_m: 0.0
pregrasp_offset_m: 0.08
approach_speed_mps: 0.2
approach_collisions: true
close_max_s: 0.8
squeeze_s: 0.15
lift_height_m: 0.2
hold_s: 0.5
# after the hold: carry 30 cm sideways on a minimum-jerk profile and stop; a drop, a slip over
# two pad widths or a swing over 45 deg (a mug spills, a box cannot be set down upright) fails
transport_distance_m: 0.3
transport_time_s: 0.6
transport_settle_s: 0.3
max_slip_m: 0.05
max_swing_deg: 45.0
trial_seed: 0
# A trial succeeds only on the part its row asks for (surfgrasp/eval/parts.py). Tolerances:
# the Panda's finger pad is about 2 cm wide; 3 cm (one and a half pads) from the expert grasp
# centre still closes on the stretch of handle or rim the expert grasp holds. 45 deg is half
# the 90 deg between a handle's side approach and a rim's approach from above.
check_parts: true
parts:
  handle: {kind: pose, position_tol_m: 0.03, angle_tol_deg: 45.0}
  rim: {kind: rim, position_tol_m: 0.03, angle_tol_deg: 45.0}
  # the side, clear of the bottom tenth (fingertips on the table) and the top tenth (cap, lid)
  cylinder: {kind: side, angle_tol_deg: 45.0, height_fracs: [0.1, 0.9]}
success_lift_fraction: 0.8
success_contact_dist_m: 0.002
closed_gap_m: 0.002
scan:
  num_views: 6
  ring_radius_m: 0.45
  elevation_rad: 0.6
  azimuth_offset_rad: 0.0
  top_view: true
  top_height_m: 0.45
  look_at_height_m: 0.06
  width_px: 160
  height_px: 120
  fov_y_rad: 0.785398
  near_m: 0.05
  far_m: 2.0
  # RGB-D sensor model (surfgrasp/sim/camera.py `sense`); false: the renderer's exact depth
  depth_noise: true
  axial_std_m: 0.0012          # axial std a + b (z - z0)^2: Nguyen, Izadi & Lovell, 3DIMPVT 2012
  axial_std_quad_per_m: 0.0019
  axial_std_z0_m: 0.4
  lateral_std_per_m: 0.0013675213675213675  # 0.8 px / 585 px per metre of depth (same paper)
  quant_step_per_m: 0.00285    # depth step c z^2 (1/8 px disparity): Khoshelham & Elberink, Sensors 2012
  edge_jump_m: 0.02            # pixels at a depth jump above this ...
  edge_dropout: 0.5            # ... return no depth with this probability per sensor pixel
  sensor_focal_px: 585.0       # the Kinect's focal length: a render pixel at an edge drops at 0.5 x f / 585
  # scene: the object out of the cloud of every pixel by perception/scene.py (as on a robot);
  # mask: the simulator's segmentation mask (with depth_noise: false, the old noiseless scans)
  segmentation: scene
  segment:  # table plane removal and clustering (values of transfer.scene)
    voxel_m: 0.003
    plane_distance_m: 0.004
    plane_iterations: 500
    max_tilt_deg: 30.0
    min_height_m: 0.006
    base_height_m: 0.002
    cluster_eps_m: 0.012
    cluster_min_points: 10
    min_object_points: 50
    seed: 0
  outlier_neighbors: 16
  outlier_std_ratio: 2.0
  voxel_size_m: 0.003
scan_seed: 0
# Every val and test object is scanned (and lifted) at this many seeded random yaws:
# Table 3's n per row is objects x scan_yaws.
scan_yaws: 3
scan_processes: 2  # one per core of the 2-core default machine; every scan is seeded on its own
