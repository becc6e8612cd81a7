"""The NDF baseline inside stages `transfer` and `precision` (docs/ndf.md).

Two methods per object: ``ndf`` on the wrist-camera scan, ``ndf-cad`` on points sampled
from the object's mesh posed at its true scan pose (the paper ran NDF on CAD-sampled
points: NDF did poorly on partial scans). Both use the demonstration of the row's surface
model (the same anchor, demonstrated grasp and opening as ours), encoded once per surface
from the anchor's mesh surface points.
"""

from __future__ import annotations

import logging
import zlib

import numpy as np
import torch

from surfgrasp.artifacts import Workspace
from surfgrasp.ndf.config import NdfTransferConfig
from surfgrasp.ndf.model import NdfMissingError, NdfNet, load_ndf
from surfgrasp.transfer.ndf import NdfDemo, encode_demo, transfer_ndf
from surfgrasp.transfer.result import GraspResult
from surfgrasp.transfer.surface_model import SurfaceModel

log = logging.getLogger(__name__)

METHODS = ("ndf", "ndf-cad")


def cad_cloud(ws: Workspace, name: str, T_W_O: np.ndarray, n: int, seed: int) -> np.ndarray:
    """(n, 3) points sampled from data/meshes/<name>/mesh.obj, posed by T_W_O."""
    import trimesh

    mesh = trimesh.load(ws.mesh_file(name), force="mesh", process=False)
    pts = np.asarray(trimesh.sample.sample_surface(mesh, n, seed=seed)[0], np.float64)
    return pts @ T_W_O[:3, :3].T + T_W_O[:3, 3]


class NdfRunner:
    """The trained NDF, its demonstrations per surface, and both methods on one object."""

    def __init__(self, net: NdfNet | None, cfg: NdfTransferConfig):
        self.net, self.cfg = net, cfg
        self.demos: dict[str, NdfDemo] = {}
        self.times: dict[str, list[float]] = {m: [] for m in METHODS}

    @classmethod
    def load(cls, ws: Workspace, cfg: NdfTransferConfig) -> NdfRunner:
        """The runner of artifacts/models/ndf; without a trained model NDF is skipped (a warning)."""
        try:
            net = load_ndf(ws.ndf_model_dir)
        except NdfMissingError as err:
            log.warning("NDF skipped: %s", err)
            net = None
        return cls(net, cfg)

    @property
    def available(self) -> bool:
        return self.net is not None

    def trained(self) -> NdfNet:
        if self.net is None:
            raise RuntimeError("NDF: no trained model (artifacts/models/ndf); check `available` first")
        return self.net

    def runs_row(self, row: str) -> bool:
        return self.available and row in self.cfg.rows

    def time_stats(self) -> dict:
        """Mean and max wall time per transfer [s] of each method so far, with the count."""
        return {
            m: {
                "per_transfer_mean": float(np.mean(v)),
                "per_transfer_max": float(np.max(v)),
                "transfers": len(v),
                "starts": self.cfg.starts,
                "steps": self.cfg.steps,
            }
            for m, v in self.times.items()
            if v
        }

    def demo(self, sm: SurfaceModel) -> NdfDemo:
        if sm.surface not in self.demos:
            if sm.anchor_points is None:
                raise ValueError(f"NDF needs the anchor's ({sm.anchor}) mesh to encode the demonstration")
            seed = int(
                np.random.SeedSequence([self.cfg.seed, zlib.crc32(sm.surface.encode())]).generate_state(1)[0]
            )
            self.demos[sm.surface] = encode_demo(
                self.trained(),
                sm.anchor_points,
                sm.T_O_D @ sm.T_A_G,
                sm.opening_m,
                sm.surface,
                self.cfg,
                seed,
            )
        return self.demos[sm.surface]

    def transfer(
        self,
        ws: Workspace,
        sm: SurfaceModel,
        name: str,
        scan_W: np.ndarray,
        T_W_O: np.ndarray,
        seed: int,
        offset_m: float,
    ) -> list[GraspResult]:
        """``ndf`` on the scan and ``ndf-cad`` on the posed mesh's points, each from its own seed."""
        return [self.transfer_one(ws, sm, name, scan_W, T_W_O, seed, offset_m, m) for m in METHODS]

    def transfer_one(
        self,
        ws: Workspace,
        sm: SurfaceModel,
        name: str,
        scan_W: np.ndarray,
        T_W_O: np.ndarray,
        seed: int,
        offset_m: float,
        method: str,
        starts_T_W_G: np.ndarray | None = None,
    ) -> GraspResult:
        """One of :data:`METHODS` (``ndf``: on ``scan_W``; ``ndf-cad``: on the mesh posed by
        ``T_W_O``); the same result as that method's entry of :meth:`transfer`. ``starts_T_W_G``
        (S, 4, 4): initial grasp poses instead of random starts (Table 2's protocol)."""
        if method not in METHODS:
            raise ValueError(f"NDF method {method!r}: allowed {METHODS}")
        demo = self.demo(sm)
        cloud = scan_W if method == "ndf" else cad_cloud(ws, name, T_W_O, self.cfg.cad_points, seed % (2**31))
        gen = torch.Generator().manual_seed(
            int(np.random.SeedSequence([seed, zlib.crc32(method.encode())]).generate_state(1)[0])
        )
        out = transfer_ndf(self.trained(), demo, cloud, self.cfg, gen, offset_m, method, starts_T_W_G)
        self.times[method].append(out.time_s)
        return out
