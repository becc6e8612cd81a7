"""Table 1 scores of one trained alignment model: reconstructed and perturbed Chamfer.

All geometry is in unit-sphere units. The reconstruction of shape i is the zero level set
of its code's SDF in the aligned frame A; it is compared with the ground truth in
canonical pose (frame N, which equals A because the anchor is unperturbed). The
perturbed score compares the ground truth as the model received it (frame D) with the
same canonical ground truth: the misalignment the model had to undo.
"""

from __future__ import annotations

import zlib

import numpy as np
import trimesh

from surfgrasp.eval.chamfer import chamfer_meshes
from surfgrasp.eval.reconstruct import marching_cubes_mesh, model_sdf_fn

# Table 1 reports the Chamfer distance x 1e-3: scores are multiplied by this.
CHAMFER_REPORT_FACTOR = 1e3


def reconstruct_shape(
    model, code, sphere_radius: float, half_extent: float, resolution: int
) -> trimesh.Trimesh:
    """Mesh of one code's SDF in A on a grid over [-half_extent, half_extent]^3 (unit-sphere units)."""
    return marching_cubes_mesh(model_sdf_fn(model, code, sphere_radius), half_extent, resolution)


def shape_scores(
    recon_A: trimesh.Trimesh, mesh_N: trimesh.Trimesh, T_D_N: np.ndarray, n_points: int, seed: int
) -> dict[str, float]:
    """Reconstructed and perturbed Chamfer (x 1e-3) of one shape; NaN for an empty reconstruction."""
    perturbed = mesh_N.copy()
    perturbed.apply_transform(T_D_N)
    recon = chamfer_meshes(recon_A, mesh_N, n_points, seed) if len(recon_A.faces) else float("nan")
    return {
        "recon_chamfer": recon * CHAMFER_REPORT_FACTOR,
        "perturbed_chamfer": chamfer_meshes(perturbed, mesh_N, n_points, seed) * CHAMFER_REPORT_FACTOR,
    }


def chamfer_seed(base: int, name: str, repeat: int) -> int:
    """A fixed surface-sampling seed per (shape, repetition), so scores are reproducible."""
    return int(np.random.default_rng([base, repeat, zlib.crc32(name.encode())]).integers(2**31))


def summarise_repeats(per_repeat: list[list[dict]]) -> dict[str, float | None]:
    """Mean and std over repetitions of each repetition's mean score (non-anchor shapes).

    ``per_repeat[k]`` holds the rows of repetition k (anchor first); each row has the
    keys of :func:`shape_scores` and the pose errors ``rot_err_deg``, ``trans_err``,
    ``tilt_err_deg``. The std is the population std (ddof 0) over repetitions.
    """
    keys = {
        "recon_chamfer": "recon_chamfer",
        "perturbed_chamfer": "perturbed_chamfer",
        "rot_err_deg": "pose_rot_err",
        "trans_err": "pose_trans_err",
        "tilt_err_deg": "pose_tilt_err",
    }
    out: dict[str, float] = {}
    for key, name in keys.items():
        means = np.array([np.nanmean([r[key] for r in rows[1:]]) for rows in per_repeat])
        unit = "_deg" if key.endswith("_deg") else ""
        # None (JSON null) where every reconstruction of a repetition failed.
        finite = bool(np.all(np.isfinite(means)))
        out[f"{name}_mean{unit}"] = float(np.mean(means)) if finite else None
        out[f"{name}_std{unit}"] = float(np.std(means)) if finite else None
    out["recon_failures"] = int(sum(np.isnan(r["recon_chamfer"]) for rows in per_repeat for r in rows))
    return out
