# Lift evaluation (Table 3). Physics, thresholds and the hand: the `sim` group.
processes: 2  # one per core of the 2-core default machine
record_every_steps: 24  # 0.1 s of simulated time at the 1/240 s step
trace_points: 400
