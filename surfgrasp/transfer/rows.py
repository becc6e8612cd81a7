"""Table 3 rows on a workspace: their surface models, their objects of a split, their seeds
(shared by stages `tune` and `transfer`)."""

from __future__ import annotations

import logging
from pathlib import Path

from surfgrasp.artifacts import Workspace, object_seed
from surfgrasp.transfer.config import RowSpec
from surfgrasp.transfer.surface_model import (
    ModelMissingError,
    SurfaceModel,
    load_surface_model,
)

log = logging.getLogger(__name__)


def load_models(
    ws: Workspace, surfaces: set[str], quantile: float, ablation: bool = False
) -> dict[str, SurfaceModel]:
    """The trained surface models among ``surfaces`` (``ablation``: those of stage
    train_ablation); missing ones are skipped with a warning."""
    out = {}
    for s in sorted(surfaces):
        try:
            out[s] = load_surface_model(
                ws, s, quantile=quantile, models_dir=ws.ablation_models_dir if ablation else None
            )
        except ModelMissingError as err:
            log.warning(
                "transfer: %s; %s",
                err,
                "its ablation method is skipped" if ablation else "its rows are skipped",
            )
    return out


def load_models_at(root: Path, surfaces: tuple[str, ...], quantile: float) -> dict[str, SurfaceModel]:
    """:func:`load_models` of the workspace at ``root``: the loader of worker processes
    (transfer/pool.py pickles it with its arguments)."""
    return load_models(Workspace(root), set(surfaces), quantile)


def row_objects(index: list[dict], row: RowSpec, split: str = "test") -> list[dict]:
    """Index entries of one split's objects of the row's families and group."""
    return [
        e
        for e in index
        if e["split"] == split and e["family"] in row.families and e.get("group", "") == row.group
    ]


def fit_seed(base_seed: int, row: str, name: str, yaw_index: int) -> int:
    """Seed of the fitting of one object of a row at one yaw (split-independent)."""
    return object_seed(base_seed, f"{row}/{name}" if yaw_index == 0 else f"{row}/{name}/yaw{yaw_index}")
