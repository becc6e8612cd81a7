"""The paper's published numbers (Tekden et al., RA-L 2023), for side-by-side tables."""

# Table 1: two-way Chamfer x 1e-3, (reconstructed, perturbed).
TABLE1 = {"mugs": (1.5, 17.5), "chairs": (5.8, 20.7), "planes": (7.8, 25.2), "cars": (0.8, 20.1)}

# Table 2: normalised spatial error (max 1) per yaw perturbation in degrees.
TABLE2_YAWS = (0, 10, 20, 30, 40)
TABLE2 = {
    "ours": (0.16, 0.15, 0.16, 0.16, 0.47),
    "naive": (0.18, None, None, None, 1.00),  # the summary gives 0.18 at 0 deg rising to 1.00
    "ndf": (0.29, 0.42, 0.30, 0.53, 0.43),  # NDF on points sampled from the CAD model
}
TABLE2_SUCCESS_NDF = (100, 88, 100, 88, 94)  # lift success % per yaw
TABLE2_TIME_S = {"ours": 4.62, "ndf": 62.2}  # 8 candidates / 8 poses, on the paper's GPU
TABLE2_SUCCESS_OURS = "100% up to 30 deg, 81% at 40 deg"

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
