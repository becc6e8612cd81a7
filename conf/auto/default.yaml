# `--surface auto` and stage `auto` (surfgrasp/transfer/auto.py, surfgrasp/pipeline/auto.py).
# Stage `auto` fits every surface model to every val object (ring candidates, each surface's
# val-chosen fitting settings), lift-tests each best grasp, and fits per surface the chance
# that a grasp with a given fit error and feasibility lifts. It keeps `rule` unless another rule lifts
# min_gain more val objects, and reports every rule on test objects of every family.
rule: calibrated_feasible  # calibrated_feasible, calibrated, raw_feasible or raw
min_gain: 2  # as tune.min_gain: a one-object gain on val is noise
ridge: 1.0  # L2 penalty on each calibration's slopes (standardised log fit error, feasibility)
val_objects: 0  # val objects per family (0: all)
test_objects: 8  # test objects per family (0: all), each at its first scanned yaw
# the real development set (data/real/README.md): its test objects scored apart, its val ones join val
groups: [real]
processes: 2  # one per core of the 2-core default machine
trace_objects: 3  # objects per split drawn into the trace with every surface's grasp
