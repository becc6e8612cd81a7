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
TABLE2_TIME_S = {"ours": 4.62, "ndf": 62.2}  # 8 candidates / 8 poses, on the paper's GPU

# Table 3: per row, (success %, post-grasp motion cm; None where nothing was held) of ours
# and of NOCS at each yaw error, and the number of test objects.
TABLE3_NOCS_YAWS = (0, 20, 40, 60, 80)
TABLE3 = {
    "mugs-handle": {
        "n": 16,
        "ours": (100, 0.2),
        "nocs": ((100, 0.58), (100, 0.7), (12, 1.66), (0, None), (0, None)),
    },
    "mugs-rim": {
        "n": 16,
        "ours": (100, 0.41),
        "nocs": ((100, 0.57), (100, 0.66), (100, 1.32), (100, 1.94), (100, 2.3)),
    },
    "bags-handle": {
        "n": 23,
        "ours": (87, 0.2),
        "nocs": ((100, 0.73), (91, 1.02), (83, 1.57), (30, 2.67), (4, 0.25)),
    },
    "bowls-rim": {
        "n": 65,
        "ours": (98, 0.66),
        "nocs": ((100, 1.06), (98, 1.09), (98, 1.14), (100, 1.14), (97, 1.07)),
    },
    "headphones-rim": {
        "n": 22,
        "ours": (91, 0.69),  # the paper's "earphones-rim"
        "nocs": ((100, 0.62), (100, 1.63), (95, 2.84), (68, 3.53), (45, 3.48)),
    },
    "bottles-cylinder": {
        "n": 35,
        "ours": (94, 0.59),
        "nocs": ((80, 0.67), (77, 0.76), (71, 0.65), (80, 0.99), (80, 0.62)),
    },
}
# (success %, motion cm, objects) of ours per row, for callers that need only those.
TABLE3_OURS = {row: (*v["ours"], v["n"]) for row, v in TABLE3.items()}
TABLE3_NOCS_NOTE = (
    "Paper: NOCS with 0 deg yaw error is about as good as ours; with yaw error it degrades, worst on "
    "non-symmetric parts: mug handles 100 / 100 / 12 / 0 / 0 % at 0 / 20 / 40 / 60 / 80 deg, bags "
    "100 to 4 %, "
    "earphones 100 to 45 %; rims of symmetric mugs and bowls stay near 100 %. The paper has no "
    "boxes or cans rows."
)
