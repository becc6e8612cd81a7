# YCB's pitcher base (019): 24.2 cm tall, 18.9 x 13.3 cm, turned -43 deg about z. Measured by tools/measure_grasps.py.
handle:  # on the handle's outer bar at the handle's mid-height, pinching the bar across y
  origin_m: [0.1045, 0.0014, 0.1562]
  approach: [-1, 0, 0]
  closing: [0, 1, 0]
  opening_m: 0.0325  # the bar's 1.85 cm width + 7 mm each side
