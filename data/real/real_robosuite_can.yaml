# robosuite's can (can.stl): 8 cm tall, 5 cm across.
cylinder:  # from -x onto the body at 40% of its height, closing across y
  origin_m: [-0.0005, 0.0, 0.032]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0639  # the 4.99 cm body + 7 mm each side
