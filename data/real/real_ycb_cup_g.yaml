# YCB's stacking cup g (065-g): 7.4 cm tall, 8.7 x 8.8 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0367, 0.0, 0.064]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0259  # the 1.9 mm wall + 12 mm each side
