"""Names every workspace folder and file; dvc.yaml declares the same paths.

Stages read and write only through this module, so a path changes in one place.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

# The repository root is where pyproject.toml and dvc.yaml live.
_MARKERS = ("dvc.yaml", "pyproject.toml")


def find_root(start: Path | None = None) -> Path:
    """Return the project root.

    DVC sets ``DVC_ROOT`` for every stage and, in queued experiments, points it at the
    parent repository rather than the temporary copy; otherwise search upward from
    ``start`` (default: the current directory) for dvc.yaml / pyproject.toml.
    """
    env = os.environ.get("DVC_ROOT")
    if env:
        return Path(env).resolve()
    here = (start or Path.cwd()).resolve()
    for candidate in (here, *here.parents):
        if all((candidate / marker).is_file() for marker in _MARKERS):
            return candidate
    raise FileNotFoundError(f"no surfgrasp project (dvc.yaml + pyproject.toml) above {here}")


@dataclass(frozen=True)
class Workspace:
    """All artifact locations below one project root (the working copy a stage runs in)."""

    root: Path

    @classmethod
    def here(cls) -> "Workspace":
        """The workspace of the current directory (the copy DVC runs the stage in)."""
        here = Path.cwd().resolve()
        for candidate in (here, *here.parents):
            if all((candidate / marker).is_file() for marker in _MARKERS):
                return cls(candidate)
        raise FileNotFoundError(f"no surfgrasp project (dvc.yaml + pyproject.toml) above {here}")

    # -- configuration -------------------------------------------------------------
    @property
    def params_file(self) -> Path:
        return self.root / "params.yaml"

    @property
    def conf_dir(self) -> Path:
        return self.root / "conf"

    # -- stage prepare -------------------------------------------------------------
    @property
    def meshes_dir(self) -> Path:
        return self.root / "data" / "meshes"

    def object_dir(self, name: str) -> Path:
        return self.meshes_dir / name

    @property
    def index_file(self) -> Path:
        """data/meshes/index.json: every object's family and split."""
        return self.meshes_dir / "index.json"

    # -- stage sample --------------------------------------------------------------
    @property
    def sdf_dir(self) -> Path:
        return self.root / "data" / "sdf"

    def sdf_file(self, name: str) -> Path:
        return self.sdf_dir / f"{name}.npz"

    # -- stage train@<surface> -------------------------------------------------------
    def model_dir(self, surface: str) -> Path:
        """Trained weights, codes, demonstration and transferred training grasps."""
        return self.root / "artifacts" / "models" / surface

    def checkpoint_dir(self, surface: str) -> Path:
        """Training checkpoints, so an interrupted run resumes: scratch, not a DVC output
        (keyed by params and data, see pipeline/train.py guard_checkpoints)."""
        return self.root / "artifacts" / "checkpoints" / surface

    # -- stage train_ablation@<surface> ----------------------------------------------
    def ablation_model_dir(self, surface: str) -> Path:
        """The surface model trained with ``ablation.hyper_mode`` (the film/full ablation;
        its config.json names the mode)."""
        return self.root / "artifacts" / "ablation_models" / surface

    def ablation_checkpoint_dir(self, surface: str) -> Path:
        return self.root / "artifacts" / "checkpoints" / f"ablation_{surface}"

    # -- stages scan, transfer, precision ------------------------------------------
    @property
    def scans_dir(self) -> Path:
        """artifacts/scans/<object>__yaw<k>.npz: merged world-frame clouds of the val and test
        objects, each at ``sim.scan_yaws`` seeded yaws."""
        return self.root / "artifacts" / "scans"

    def scan_file(self, name: str, yaw_index: int = 0) -> Path:
        """The scan of object ``name`` at its ``yaw_index``-th seeded yaw."""
        return self.scans_dir / f"{name}__yaw{yaw_index}.npz"

    # -- stage tune ----------------------------------------------------------------
    @property
    def tune_dir(self) -> Path:
        """artifacts/tune/: choices.json (the val-chosen transfer settings), trials.json."""
        return self.root / "artifacts" / "tune"

    @property
    def choices_file(self) -> Path:
        return self.tune_dir / "choices.json"

    @property
    def transfer_dir(self) -> Path:
        """artifacts/transfer/grasps.json: transferred grasps per row, object and method."""
        return self.root / "artifacts" / "transfer"

    @property
    def grasps_file(self) -> Path:
        return self.transfer_dir / "grasps.json"

    @property
    def precision_table(self) -> Path:
        """artifacts/precision/table2.md: Table 2 beside the paper's numbers."""
        return self.root / "artifacts" / "precision" / "table2.md"

    # -- stage align ---------------------------------------------------------------
    @property
    def align_dir(self) -> Path:
        """artifacts/align/: table1.md, results.json, meshes/<category>/<object>.obj."""
        return self.root / "artifacts" / "align"

    # -- stages evaluate, report ---------------------------------------------------
    @property
    def evaluate_dir(self) -> Path:
        """artifacts/evaluate/trials.json: every lift trial's outcome."""
        return self.root / "artifacts" / "evaluate"

    @property
    def report_dir(self) -> Path:
        """artifacts/report/: report.md and its PNG plots."""
        return self.root / "artifacts" / "report"

    # -- metrics and traces --------------------------------------------------------
    def metrics_file(self, stage: str) -> Path:
        return self.root / "metrics" / f"{stage}.json"

    @property
    def traces_dir(self) -> Path:
        return self.root / "artifacts" / "traces"

    def trace_file(self, stage: str) -> Path:
        return self.traces_dir / f"{stage}.rrd"

    # -- sweeps ----------------------------------------------------------------------
    @property
    def sweeps_dir(self) -> Path:
        """artifacts/sweeps/<sweep>/job_<n>/: one `surfgrasp sweep` job's workspace and log."""
        return self.root / "artifacts" / "sweeps"
