# YCB's stacking cup i (065-i): 7.6 cm tall, 9.8 x 9.8 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0413, 0.0, 0.0656]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0259  # the 1.9 mm wall + 12 mm each side
