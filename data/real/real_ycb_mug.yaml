# YCB's mug (025): 8.1 cm tall, 11.7 x 9.3 cm, turned 3 deg about z. Measured by tools/measure_grasps.py.
handle:  # on the handle's outer bar at the handle's mid-height, pinching the bar across y
  origin_m: [0.0661, 0.0001, 0.0414]
  approach: [-1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0262  # the bar's 1.22 cm width + 7 mm each side
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0403, 0.0, 0.0713]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0252  # the 1.2 mm wall + 12 mm each side
