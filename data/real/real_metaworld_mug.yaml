# Meta-World's mug (coffeemachine/mug.stl with handle.stl): 6.6 cm tall, its handle at +x.
handle:  # on the handle's outer bar at the handle's mid-height, pinching the bar across y
  origin_m: [0.0492, 0.0, 0.0416]
  approach: [-1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0241  # the bar's 1.01 cm width + 7 mm each side
rim:  # from above, 1 cm below the rim, across the wall opposite the handle
  origin_m: [-0.024, 0.0, 0.0556]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0299  # the 5.9 mm wall + 12 mm each side
