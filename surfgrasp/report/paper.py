"""The paper's published numbers (Tekden et al., RA-L 2023), for side-by-side tables."""

# Table 1: two-way Chamfer x 1e-3, (reconstructed, perturbed).
TABLE1 = {"mugs": (1.5, 17.5), "chairs": (5.8, 20.7), "planes": (7.8, 25.2), "cars": (0.8, 20.1)}

# Table 2 on 16 mugs' handles: per method, per yaw perturbation in degrees,
# (normalised error mean, its std, lift success %). NDF ran on points sampled from the CAD model.
TABLE2_YAWS = (0, 10, 20, 30, 40)
TABLE2 = {
    "ours": ((0.16, 0.1, 100), (0.15, 0.1, 100), (0.16, 0.1, 100), (0.16, 0.1, 100), (0.47, 0.7, 81)),
    "ndf": ((0.29, 0.2, 100), (0.42, 0.2, 88), (0.30, 0.1, 100), (0.53, 0.8, 88), (0.43, 0.2, 94)),
    "naive": ((0.18, 0.1, 100), (0.30, 0.1, 100), (0.52, 0.1, 100), (0.76, 0.1, 0), (1.00, 0.1, 0)),
}
TABLE2_OBJECTS = 16

# Table 3: (success %, post-grasp motion cm) of ours per row; the number of test objects.
TABLE3_OURS = {
    "mugs-handle": (100, 0.2, 16),
    "mugs-rim": (100, 0.41, 16),
    "bags-handle": (87, 0.2, 23),
    "bowls-rim": (98, 0.66, 65),
    "headphones-rim": (91, 0.69, 22),  # the paper's "earphones-rim"
    "bottles-cylinder": (94, 0.59, 35),
}
TABLE3_NOCS_NOTE = (
    "Paper: NOCS with 0 deg yaw error is about as good as ours; with 20/40/60/80 deg error it degrades, "
    "worst on non-symmetric objects (mug handles fail from 20 deg on)."
)
