# YCB's stacking cup d (065-d): 6.9 cm tall, 7.1 x 7.1 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0298, 0.0, 0.0589]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0257  # the 1.7 mm wall + 12 mm each side
