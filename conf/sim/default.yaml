# PyBullet scene (surfgrasp.sim.config.SimConfig) and the scanning camera (ScanConfig).
# Field docs: surfgrasp/sim/config.py. scan_seed drives the val/test objects' yaws and depth noise.
table_height_m: 0.0
table_half_extent_m: 0.5
table_thickness_m: 0.05
time_step_s: 0.004166666666666667
solver_iterations: 30
gravity_mps2: 9.81
object_mass_kg: 0.25
object_lateral_friction: 0.5
object_spinning_friction: 0.003
object_rolling_friction: 0.0001
object_linear_damping: 0.1
object_angular_damping: 0.1
table_lateral_friction: 0.5
finger_lateral_friction: 1.0
finger_spinning_friction: 0.1
drop_height_m: 0.003
placement_jitter_m: 0.0
settle_max_steps: 240
settle_lin_vel_mps: 0.002
settle_ang_vel_rps: 0.02
hand_max_force_n: 300.0
gripper_force_n: 40.0
finger_speed_mps: 0.1
finger_open_margin_m: 0.0
pregrasp_offset_m: 0.08
approach_speed_mps: 0.2
approach_collisions: true
close_max_s: 0.8
squeeze_s: 0.15
lift_height_m: 0.2
hold_s: 0.5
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
  noise_std_m: 0.0
  noise_std_min_m: 0.0
  outlier_neighbors: 16
  outlier_std_ratio: 2.0
  voxel_size_m: 0.003
scan_seed: 0
# Every val and test object is scanned (and lifted) at this many seeded random yaws:
# Table 3's n per row is objects x scan_yaws.
scan_yaws: 3
scan_processes: 2  # one per core of the 2-core default machine; every scan is seeded on its own
