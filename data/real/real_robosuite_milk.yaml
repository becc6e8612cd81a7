# robosuite's milk carton (milk.stl): 16 cm tall, 4.4 x 4.4 cm.
cylinder:  # from -x onto the carton at 40% of its height, closing across y
  origin_m: [0.0, 0.0, 0.064]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0581  # the 4.41 cm carton + 7 mm each side
