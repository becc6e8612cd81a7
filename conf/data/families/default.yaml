# Parameter ranges of the procedural families, [low, high] in metres unless named otherwise.
# Field docs: surfgrasp/objects/params.py (the schema; its defaults equal these values).
mug:
  height_m:
  - 0.08
  - 0.12
  radius_m:
  - 0.035
  - 0.047
  profiles:
  - straight
  - tapered
  - barrel
  taper_m:
  - 0.003
  - 0.008
  bulge_m:
  - 0.003
  - 0.006
  wall_thickness_m:
  - 0.004
  - 0.007
  bottom_thickness_m:
  - 0.006
  - 0.01
  handle_shapes:
  - round
  - d
  - square
  - ear
  handle_span_m:
  - 0.045
  - 0.068
  handle_center_frac:
  - 0.45
  - 0.58
  handle_gap_m:
  - 0.032
  - 0.04
  handle_thickness_m:
  - 0.007
  - 0.012
  handle_width_m:
  - 0.008
  - 0.016
  angular_sections: 72
  handle_path_points: 48
bowl:
  height_m:
  - 0.05
  - 0.09
  top_radius_m:
  - 0.06
  - 0.1
  foot_frac:
  - 0.4
  - 0.6
  profile_power:
  - 1.6
  - 2.4
  wall_thickness_m:
  - 0.004
  - 0.007
  bottom_thickness_m:
  - 0.005
  - 0.009
  angular_sections: 72
bottle:
  height_m:
  - 0.16
  - 0.3
  half_width_y_m:
  - 0.022
  - 0.032
  aspect_x:
  - 1.15
  - 1.5
  sections:
  - round
  - rounded_square
  - elliptic
  shoulder_frac:
  - 0.55
  - 0.7
  neck_frac:
  - 0.12
  - 0.2
  neck_radius_m:
  - 0.011
  - 0.016
  ring_points: 64
can:
  height_m:
  - 0.09
  - 0.16
  radius_m:
  - 0.026
  - 0.033
  rim_height_m:
  - 0.002
  - 0.004
  angular_sections: 64
box:
  size_x_m:
  - 0.06
  - 0.2
  size_y_m:
  - 0.03
  - 0.064
  height_m:
  - 0.08
  - 0.25
bag:
  height_m:
  - 0.18
  - 0.3
  top_width_m:
  - 0.2
  - 0.34
  bottom_width_ratio:
  - 0.8
  - 1.05
  depth_m:
  - 0.08
  - 0.15
  handle_span_frac:
  - 0.35
  - 0.6
  handle_rise_m:
  - 0.06
  - 0.11
  handle_thickness_m:
  - 0.008
  - 0.014
  handle_width_m:
  - 0.016
  - 0.03
  handle_path_points: 48
headphones:
  cup_radius_m:
  - 0.03
  - 0.045
  cup_height_m:
  - 0.03
  - 0.045
  cup_wall_m:
  - 0.004
  - 0.007
  cup_bottom_m:
  - 0.004
  - 0.007
  cup_distance_m:
  - 0.13
  - 0.18
  band_reach_m:
  - 0.08
  - 0.12
  band_thickness_m:
  - 0.008
  - 0.013
  band_height_m:
  - 0.014
  - 0.024
  angular_sections: 64
  band_path_points: 64
prim_cylinder:
  radius_m:
  - 0.01
  - 0.033
  height_m:
  - 0.08
  - 0.25
  angular_sections: 64
prim_cuboid:
  size_x_m:
  - 0.02
  - 0.066
  size_y_m:
  - 0.02
  - 0.066
  height_m:
  - 0.08
  - 0.25
# Cups and pitchers: the mug generator at about half and twice a mug's size
# (surfgrasp/objects/params.py _cup_params, _pitcher_params).
cup:
  height_m:
  - 0.055
  - 0.08
  radius_m:
  - 0.026
  - 0.038
  profiles:
  - straight
  - tapered
  - barrel
  taper_m:
  - 0.002
  - 0.006
  bulge_m:
  - 0.002
  - 0.004
  wall_thickness_m:
  - 0.0025
  - 0.0045
  bottom_thickness_m:
  - 0.004
  - 0.007
  handle_shapes:
  - round
  - d
  - square
  - ear
  handle_span_m:
  - 0.026
  - 0.04
  handle_center_frac:
  - 0.45
  - 0.6
  handle_gap_m:
  - 0.016
  - 0.026
  handle_thickness_m:
  - 0.005
  - 0.009
  handle_width_m:
  - 0.006
  - 0.012
  angular_sections: 72
  handle_path_points: 48
pitcher:
  height_m:
  - 0.16
  - 0.24
  radius_m:
  - 0.05
  - 0.072
  profiles:
  - straight
  - tapered
  - barrel
  taper_m:
  - 0.004
  - 0.012
  bulge_m:
  - 0.004
  - 0.01
  wall_thickness_m:
  - 0.004
  - 0.007
  bottom_thickness_m:
  - 0.006
  - 0.01
  handle_shapes:
  - round
  - d
  - square
  - ear
  handle_span_m:
  - 0.09
  - 0.15
  handle_center_frac:
  - 0.5
  - 0.62
  handle_gap_m:
  - 0.035
  - 0.055
  handle_thickness_m:
  - 0.01
  - 0.016
  handle_width_m:
  - 0.012
  - 0.022
  angular_sections: 72
  handle_path_points: 48
grasp:
  handle_clearance_m: 0.007
  rim_clearance_m: 0.012
  cylinder_clearance_m: 0.007
  max_opening_m: 0.08
  rim_depth_m: 0.01
  cylinder_height_frac: 0.4
  side_reach_m: 0.03
collision:
  wall_sectors: 16
  wall_slabs: 4
  tube_segments: 12
