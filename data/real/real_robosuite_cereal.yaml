# robosuite's cereal box (cereal.stl): 15 cm tall, 10 x 3 cm.
cylinder:  # from -x, 3 cm behind the near face at 40% of the height, closing across the 3 cm side
  origin_m: [-0.02, 0.0, 0.06]
  approach: [1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.044  # the 3 cm side + 7 mm each side
