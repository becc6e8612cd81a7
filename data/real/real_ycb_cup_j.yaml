# YCB's stacking cup j (065-j): 7.5 cm tall, 10.2 x 10.3 cm. Measured by tools/measure_grasps.py.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.0434, 0.0, 0.0655]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0259  # the 1.9 mm wall + 12 mm each side
