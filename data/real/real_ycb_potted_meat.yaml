# YCB's potted meat can (010), a rectangular tin: 8.4 cm tall, 10.2 x 6.0 cm. Measured by tools/measure_grasps.py.
cylinder:  # from -x at 40% of the height, on the axis or 3 cm behind the near face, closing across y
  origin_m: [-0.0179, -0.0011, 0.0334]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0643  # the 5.03 cm width + 7 mm each side
