# pybullet_data's mug (objects/mug.obj) in its canonical frame: 10 cm tall, its handle at +x.
handle:  # on the handle's outer bar at the handle's mid-height, pinching the bar across y
  origin_m: [0.0771, 0.0, 0.05]
  approach: [-1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0249  # the bar's 1.09 cm width + 7 mm each side
rim:  # from above, 1 cm below the rim, across the wall opposite the handle
  origin_m: [-0.0368, 0.0, 0.09]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0324  # the 8.4 mm wall + 12 mm each side
