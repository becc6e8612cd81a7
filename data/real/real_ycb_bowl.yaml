# YCB's bowl (024): 5.5 cm tall, 16.1 x 16.1 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0727, 0.0, 0.045]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0248  # the 0.8 mm wall + 12 mm each side
