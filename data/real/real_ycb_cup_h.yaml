# YCB's stacking cup h (065-h): 7.5 cm tall, 9.1 x 9.2 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0387, 0.0, 0.0651]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.026  # the 2.0 mm wall + 12 mm each side
