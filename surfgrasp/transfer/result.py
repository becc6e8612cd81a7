"""One transferred grasp and its JSON form (4x4 matrices as row-major lists, metres)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def pregrasp(T_W_G: np.ndarray, offset_m: float) -> np.ndarray:
    """Pre-grasp: the grasp moved back by ``offset_m`` along its approach axis (+z of G)."""
    T = np.eye(4)
    T[2, 3] = -offset_m
    return np.asarray(T_W_G, float) @ T


@dataclass
class GraspResult:
    """A grasp in W for one object by one method."""

    method: str  # "ours", "naive", "nocs_<err>deg"
    surface: str
    T_world_grasp: np.ndarray  # (4, 4) T_W_G
    T_world_pregrasp: np.ndarray  # (4, 4)
    opening_m: float
    fit_error: float  # best candidate's fit error [model units]; nan for the baselines
    accepted: bool  # fit error below the threshold (baselines: always)
    time_s: float
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {
            "method": self.method,
            "surface": self.surface,
            "T_world_grasp": np.round(self.T_world_grasp, 8).tolist(),
            "T_world_pregrasp": np.round(self.T_world_pregrasp, 8).tolist(),
            "opening_m": float(self.opening_m),
            "fit_error": None if not np.isfinite(self.fit_error) else float(self.fit_error),
            "accepted": bool(self.accepted),
            "time_s": float(self.time_s),
            **self.extra,
        }
