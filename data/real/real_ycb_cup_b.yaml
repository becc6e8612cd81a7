# YCB's stacking cup b (065-b): 6.4 cm tall, 6.1 x 6.1 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0253, 0.0, 0.054]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0256  # the 1.6 mm wall + 12 mm each side
