# Meta-World's cup (coffeemachine/cup.stl): 6.6 cm tall, no handle.
rim:  # from above, 1 cm below the rim, across the wall at -x
  origin_m: [-0.024, 0.0, 0.0556]
  approach: [0, 0, -1]
  closing: [1, 0, 0]
  opening_m: 0.0299  # the 5.9 mm wall + 12 mm each side
