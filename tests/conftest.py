"""Shared fixtures: the project root and an isolated copy of the project for pipelines."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from surfgrasp.sweep.workspace import copy_sources

ROOT = Path(__file__).resolve().parents[1]


def copy_project(dest: Path) -> Path:
    """Copy the project's tracked inputs (what a sweep job copies, plus params.yaml) to
    ``dest`` and make it a git + DVC repo."""
    copy_sources(ROOT, dest)
    shutil.copy2(ROOT / "params.yaml", dest / "params.yaml")
    shutil.copy2(ROOT / ".gitignore", dest / ".gitignore")
    (dest / ".dvc" / ".gitignore").write_text("/config.local\n/tmp\n/cache\n")
    subprocess.run(["git", "init", "-q"], cwd=dest, check=True)
    return dest


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An isolated project copy; MLflow writes to a database inside it."""
    dest = copy_project(tmp_path / "project")
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.delenv("DVC_ROOT", raising=False)
    monkeypatch.delenv("RERUN", raising=False)
    return dest
