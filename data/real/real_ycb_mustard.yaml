# YCB's mustard bottle (006): 19.1 cm tall, 9.7 x 6.7 cm. Measured by tools/measure_grasps.py.
cylinder:  # from -x at 40% of the height, on the axis or 3 cm behind the near face, closing across y
  origin_m: [-0.0111, 0.0043, 0.0765]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0662  # the 5.22 cm width + 7 mm each side
