# YCB's bleach cleanser bottle (021): 25.1 cm tall, 10.2 x 6.8 cm. Measured by tools/measure_grasps.py.
cylinder:  # from -x at 40% of the height, on the axis or 3 cm behind the near face, closing across y
  origin_m: [-0.0097, -0.0, 0.1002]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0698  # the 5.58 cm width + 7 mm each side
