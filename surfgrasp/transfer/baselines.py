"""Baselines (docs/baselines.md, docs/method.md#baselines): naive transfer and NOCS-based transfer.

- naive: the anchor's demonstrated grasp T_O_D reused unchanged in an object frame
  estimated from the cloud alone: origin below the centroid on the resting plane, yaw 0
  (no orientation knowledge).
- NOCS, as the paper defines it: the cloud, turned into the canonical orientation given
  the true yaw plus an error (about its bounding-box centre), is normalised per axis into
  [0, 1]^3 by its min and max. The grasp is defined in those coordinates on one
  representative instance of the object type (a validation object of the family, with its
  own expert grasp, its canonical cloud sampled from its mesh) and mapped back per axis.
  The position maps per axis; the axes are the per-axis-scaled frame made orthonormal
  again, approach first (``scaled_rotation``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from surfgrasp.artifacts import Workspace, object_seed, read_grasp
from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.transfer.cloud import cloud_features
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.result import GraspResult, pregrasp
from surfgrasp.transfer.surface_model import SurfaceModel


def naive_frame(cloud_W: np.ndarray) -> np.ndarray:
    """T_W_Ohat (4, 4): the centroid's foot on the resting plane, axes of W."""
    f = cloud_features(cloud_W)
    T = np.eye(4)
    T[:2, 3], T[2, 3] = f.centroid_xy, f.bottom_z
    return T


def transfer_naive(sm: SurfaceModel, cloud_W: np.ndarray, pregrasp_offset_m: float) -> GraspResult:
    t0 = time.perf_counter()
    T_W_G = naive_frame(cloud_W) @ sm.T_O_D @ sm.T_A_G
    return GraspResult(
        "naive",
        sm.surface,
        T_W_G,
        pregrasp(T_W_G, pregrasp_offset_m),
        sm.opening_m,
        float("nan"),
        True,
        time.perf_counter() - t0,
    )


def unit_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min corner (3,), side lengths (3,)) of the points' axis-aligned box: the per-axis
    NOCS map is n = (p - lo) / size, each of x, y, z in [0, 1]."""
    pts = np.asarray(points, float)
    lo, hi = pts.min(0), pts.max(0)
    size = hi - lo
    if not np.all(size > 0):
        raise ValueError(
            f"NOCS: the cloud is flat along axis {int(np.argmin(size))} "
            f"(box sides {np.round(size, 6).tolist()} m); every side must be positive"
        )
    return lo, size


def scaled_rotation(R: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The grasp axes R (3, 3) (columns x, y, z of G in the canonical frame) after the
    per-axis scaling diag(scale), made orthonormal again: the approach z' = S z / |S z|
    (a direction along the object, mapped as one), the closing axis y' = S y with its
    z' part removed, x' = y' x z'. A frame whose axes lie along the canonical axes is
    unchanged; one in a symmetry plane (a rim grasp tilted down a sloped wall) keeps its
    approach along the scaled wall and its pads parallel to it."""
    S = np.diag(np.asarray(scale, float))
    z = S @ R[:, 2]
    z /= np.linalg.norm(z)
    y = S @ R[:, 1]
    y -= z * (y @ z)
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


@dataclass(frozen=True)
class NocsRepresentative:
    """The object type's representative instance: its expert grasp in its canonical frame O
    and the per-axis box (in O) of its canonical cloud."""

    name: str
    surface: str
    T_O_G: np.ndarray  # (4, 4) its expert grasp [m]
    opening_m: float  # its expert opening
    lo: np.ndarray  # (3,) min corner of its cloud in O [m]
    size: np.ndarray  # (3,) side lengths of that box [m]

    @property
    def grasp_nocs(self) -> np.ndarray:
        """(3,) the grasp origin in NOCS coordinates."""
        return (self.T_O_G[:3, 3] - self.lo) / self.size


def representative_name(index: list[dict], family: str, surface: str, split: str) -> str:
    """The representative of a family: the first object (by name) of ``split`` that has an
    expert ``surface`` grasp."""
    names = sorted(
        e["name"]
        for e in index
        if e["family"] == family and e["split"] == split and surface in e.get("grasps", ())
    )
    if not names:
        raise ValueError(
            f"NOCS: no '{split}' object of family '{family}' with a '{surface}' grasp in the "
            f"object index (transfer.nocs.representative_split names the split to take it from)"
        )
    return names[0]


def load_representative(ws: Workspace, name: str, surface: str, points: int, seed: int) -> NocsRepresentative:
    """The representative ``name`` with its expert ``surface`` grasp and ``points``
    area-weighted samples of its mesh (in O, so no pose is needed: the canonical cloud of the
    paper's CAD instance)."""
    import trimesh  # heavy: only where a representative is loaded

    grasp = read_grasp(ws, name, surface)
    mesh = trimesh.load(ws.mesh_file(name), force="mesh", process=False)
    pts = np.asarray(trimesh.sample.sample_surface(mesh, points, seed=seed)[0])
    lo, size = unit_box(pts)
    return NocsRepresentative(
        name, surface, np.asarray(grasp.T_obj_grasp, float), float(grasp.opening_m), lo, size
    )


def nocs_representatives(
    ws: Workspace, index: list[dict], cfg: TransferConfig
) -> dict[tuple[str, str], NocsRepresentative]:
    """{(family, surface): NOCS representative} for every family of every row that has
    objects in the index: a family configured with no objects at all has none to map onto
    (one with objects but no representative is an error, :func:`representative_name`)."""
    present = {e["family"] for e in index}
    out = {}
    for spec in cfg.rows.values():
        for family in spec.families:
            if family in present and (family, spec.surface) not in out:
                name = representative_name(index, family, spec.surface, cfg.nocs.representative_split)
                out[(family, spec.surface)] = load_representative(
                    ws, name, spec.surface, cfg.nocs.representative_points, object_seed(cfg.seed, name)
                )
    return out


def nocs_grasp(rep: NocsRepresentative, cloud_W: np.ndarray, yaw_rad: float) -> tuple[np.ndarray, float]:
    """(T_W_G (4, 4), opening [m]): the representative's grasp mapped onto a cloud given its
    canonical yaw ``yaw_rad`` (the true yaw plus the error)."""
    cloud_W = np.asarray(cloud_W, float)
    lo_W, size_W = unit_box(cloud_W)
    T_W_Ohat = yaw_T(yaw_rad)  # canonical orientation, turned about the bounding-box centre
    T_W_Ohat[:3, 3] = lo_W + 0.5 * size_W
    pts = (cloud_W - T_W_Ohat[:3, 3]) @ T_W_Ohat[:3, :3]
    lo, size = unit_box(pts)
    scale = size / rep.size
    T_Ohat_G = np.eye(4)
    T_Ohat_G[:3, :3] = scaled_rotation(rep.T_O_G[:3, :3], scale)
    T_Ohat_G[:3, 3] = lo + size * rep.grasp_nocs
    # The pads sit at +-opening/2 along y: the closing segment scales as that axis does.
    opening = rep.opening_m * float(np.linalg.norm(scale * rep.T_O_G[:3, 1]))
    return T_W_Ohat @ T_Ohat_G, opening


def transfer_nocs(
    rep: NocsRepresentative,
    cloud_W: np.ndarray,
    yaw_true_rad: float,
    yaw_error_deg: float,
    pregrasp_offset_m: float,
) -> GraspResult:
    """NOCS transfer given the canonical yaw with an error [deg]."""
    t0 = time.perf_counter()
    T_W_G, opening = nocs_grasp(rep, cloud_W, yaw_true_rad + np.radians(yaw_error_deg))
    return GraspResult(
        f"nocs_{yaw_error_deg:g}deg",
        rep.surface,
        T_W_G,
        pregrasp(T_W_G, pregrasp_offset_m),
        opening,
        float("nan"),
        True,
        time.perf_counter() - t0,
        {"yaw_error_deg": float(yaw_error_deg), "representative": rep.name},
    )
