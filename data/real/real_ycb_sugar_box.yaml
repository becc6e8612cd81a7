# YCB's sugar box (004): 17.6 cm tall, 9.4 x 4.9 cm, turned 90 deg about z. Measured by tools/measure_grasps.py.
cylinder:  # from -x at 40% of the height, on the axis or 3 cm behind the near face, closing across y
  origin_m: [-0.0161, -0.0019, 0.0704]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0576  # the 4.36 cm width + 7 mm each side
