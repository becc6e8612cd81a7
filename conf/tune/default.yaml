# Stage `tune`: the transfer settings are chosen on the val split (surfgrasp/pipeline/tune.py),
# one after the other: each row's candidate pattern (ring or the type's grasp location), then
# per surface the scale prior and sphere_radius (a row keeps its own where val shows it needs
# it: row_margin), prune_keep with the candidate read-out (transfer.select: best or feasible,
# both read off the same fits), the opening rule and max_fit_error. A step keeps the value in
# force (transfer's configured one) unless another has min_gain more successful val trials.
# Small grids: every setting is fitted and lifted on val.
yaws: 0  # all sim.scan_yaws
scale_prior: [anchor, measured]  # the anchor's size (paper) or the cloud's measured size
sphere_radius: [0.25, 0.5]
prune_keep: [2, 4]  # the configured 2 stays unless val shows 4 (twice the fitting after pruning) helps
max_fit_error: [0.05, 0.1]
# a one-trial gain is noise (another machine's retrained model moved one of a row's val trials):
# a step needs 2 more successes to move off the value in force (docs/method.md)
min_gain: 2
# a row gets its own scale_prior / sphere_radius only where val shows it: at least this many
# more successful val trials than with the surface's pooled choice (2 = a third of 6 objects)
row_margin: 2
processes: 2  # one per core of the 2-core default machine
