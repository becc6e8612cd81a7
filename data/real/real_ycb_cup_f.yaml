# YCB's stacking cup f (065-f): 7.2 cm tall, 8.1 x 8.1 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0343, 0.0, 0.0622]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0259  # the 1.9 mm wall + 12 mm each side
