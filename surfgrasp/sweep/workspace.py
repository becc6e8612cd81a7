"""A sweep job's workspace: a DVC project of its own that shares the project's DVC cache.

Each job gets a copy of the pipeline's definition and code, its own params.yaml, and a
`.dvc/config` pointing at one shared cache. `dvc repro` in the copy then takes every stage
whose command, dependencies and params are unchanged from DVC's run cache (keyed by their
content) instead of running it, so a sweep over a transfer parameter trains each model once.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from configobj import ConfigObj

from surfgrasp import io

# What a workspace needs to run the stages: the pipeline, its config and entry points, and
# the package sources (stages import this copy, so the code that ran is the code hashed);
# hydra_plugins lets DVC's own composition in the copy validate (config/compose.py); data/real
# and requirements-assets.txt are stage prepare's inputs (the real set's annotations and the
# versions of the packages its meshes come from).
PROJECT_FILES = ("dvc.yaml", "pyproject.toml", ".dvc/config", ".dvcignore", "requirements-assets.txt")
PROJECT_DIRS = ("conf", "stages", "surfgrasp", "hydra_plugins", "data/real")
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", ".*.tmp")


def copy_sources(root: Path, dest: Path) -> None:
    """Copy the project definition and code from ``root`` to ``dest`` (created)."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in PROJECT_FILES:
        src = root / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    for name in PROJECT_DIRS:
        if not (root / name).is_dir():
            raise FileNotFoundError(
                f"{root / name}: missing project folder (is {root} a surfgrasp checkout?)"
            )
        shutil.copytree(root / name, dest / name, ignore=_IGNORE, dirs_exist_ok=True)


def dvc_cache_dir(root: Path, configured: str) -> Path:
    """The cache jobs share: ``configured`` (relative to ``root``) or the project's own."""
    if configured:
        path = Path(configured).expanduser()
        return (path if path.is_absolute() else root / path).resolve()
    local = (
        ConfigObj(str(root / ".dvc" / "config.local")) if (root / ".dvc" / "config.local").is_file() else {}
    )
    shared = ConfigObj(str(root / ".dvc" / "config")) if (root / ".dvc" / "config").is_file() else {}
    for conf, base in ((local, root / ".dvc"), (shared, root / ".dvc")):
        cache_dir = conf.get("cache", {}).get("dir")
        if cache_dir:
            path = Path(cache_dir).expanduser()
            return (path if path.is_absolute() else base / path).resolve()
    return (root / ".dvc" / "cache").resolve()


def make_job_project(
    root: Path, dest: Path, params_yaml: str, cache_dir: Path, cache_type: list[str]
) -> Path:
    """Create the job's DVC project at ``dest``; return it.

    Its `.dvc/config` is the project's (remotes included) with no Git (`core.no_scm`), the
    shared ``cache_dir`` and ``cache_type`` links; its params.yaml is ``params_yaml``.
    """
    if dest.exists():
        raise FileExistsError(f"{dest}: a job workspace is already there (sweep directories are not reused)")
    copy_sources(root, dest)
    conf = ConfigObj(str(dest / ".dvc" / "config"))
    conf.setdefault("core", {})
    conf["core"]["no_scm"] = "true"
    conf["core"]["analytics"] = "false"
    conf.setdefault("cache", {})
    conf["cache"]["dir"] = str(cache_dir)
    conf["cache"]["type"] = ",".join(cache_type)
    with io.atomic_path(dest / ".dvc" / "config") as tmp:
        conf.filename = str(tmp)
        conf.write()
    io.write_text(dest / "params.yaml", params_yaml)
    return dest
