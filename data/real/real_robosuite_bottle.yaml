# robosuite's bottle (bottle.stl): 16 cm tall, 5.5 x 5.9 cm.
cylinder:  # from -x onto the body at 40% of its height, closing across y
  origin_m: [0.0, 0.0, 0.064]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0691  # the 5.51 cm body + 7 mm each side
