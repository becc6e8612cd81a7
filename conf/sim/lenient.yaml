# The lift test as it was before part checks and real physics: every object 0.25 kg, friction
# 0.5, 40 N per finger, no transport, any part counts; noiseless depth and the simulator's
# segmentation mask. `sim=lenient` runs the whole pipeline so; stage evaluate also lifts every
# grasp under it for the report's lenient column (evaluate.lenient).
defaults:
  - default
  - _self_

weigh_by_material: false
object_friction: [0.5, 0.5]
gripper_force_n: 40.0
transport_distance_m: 0.0
check_parts: false
finger_spinning_friction: 0.1
scan: {depth_noise: false, segmentation: mask}
