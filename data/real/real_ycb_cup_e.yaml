# YCB's stacking cup e (065-e): 7.1 cm tall, 7.6 x 7.5 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0319, 0.0, 0.0608]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0258  # the 1.8 mm wall + 12 mm each side
