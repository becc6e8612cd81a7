# YCB's stacking cup a (065-a): 6.2 cm tall, 5.7 x 5.7 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.023, 0.0, 0.0515]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0257  # the 1.7 mm wall + 12 mm each side
