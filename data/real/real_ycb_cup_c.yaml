# YCB's stacking cup c (065-c): 6.7 cm tall, 6.5 x 6.5 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0274, 0.0, 0.0566]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0256  # the 1.6 mm wall + 12 mm each side
