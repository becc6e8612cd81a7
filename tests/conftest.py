"""Shared fixtures: the project root and an isolated copy of the project for pipelines."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# What a fresh clone needs to run stages: config, pipeline definition and entry points.
PROJECT_FILES = ("dvc.yaml", "params.yaml", "pyproject.toml", ".dvc/config", ".dvcignore")
PROJECT_DIRS = ("conf", "stages", "surfgrasp")


@pytest.fixture
def root() -> Path:
    return ROOT


def copy_project(dest: Path) -> Path:
    """Copy the project's tracked inputs to ``dest`` and make it a git + DVC repo."""
    for name in PROJECT_FILES:
        src = ROOT / name
        if src.exists():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    for name in PROJECT_DIRS:
        shutil.copytree(ROOT / name, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
    (dest / ".dvc" / ".gitignore").write_text("/config.local\n/tmp\n/cache\n")
    subprocess.run(["git", "init", "-q"], cwd=dest, check=True)
    return dest


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An isolated project copy; MLflow writes to a database inside it."""
    dest = copy_project(tmp_path / "project")
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.delenv("DVC_ROOT", raising=False)
    monkeypatch.delenv("RERUN", raising=False)
    return dest
