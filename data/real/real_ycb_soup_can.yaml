# YCB's tomato soup can (005): 10.2 cm tall, 6.8 x 6.8 cm. Measured by tools/measure_grasps.py.
cylinder:  # from -x at 40% of the height, on the axis or 3 cm behind the near face, closing across y
  origin_m: [-0.0023, 0.0014, 0.0407]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0774  # the 6.34 cm width + 7 mm each side
