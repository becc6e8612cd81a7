"""Atomic, deterministic file writers and safe readers.

Every artifact is written to a temporary sibling first and moved into place with
``os.replace`` so that an interrupted stage never leaves a half-written file behind.
NPZ archives are written with a fixed zip timestamp so that the same arrays give
byte-identical files (numpy's own ``savez`` stamps the current time).

A temporary is named ``.<name>.pid<pid>-<start>@<host>.<random>.tmp`` (surfgrasp/owner.py):
a process killed with SIGKILL cannot remove it, and ``remove_stale_temporaries`` at the
next start of the stage removes it once its owner is known to be dead.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from surfgrasp.owner import Owner

_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)  # earliest date a zip entry can hold


# mkstemp/mkdtemp's random part is 8 characters of [a-z0-9_].
_RANDOM = r"[a-z0-9_]{8}"


def temp_prefix(path: Path) -> str:
    """Prefix of this process's temporaries for ``path`` (see the module docstring)."""
    return f".{path.name}.{Owner.current().token}."


def remove_stale_temporaries(path: Path | str) -> list[Path]:
    """Remove the temporaries of ``path`` left by dead processes; return what was removed.

    Only names made for ``path`` itself are considered. A temporary whose owner lives, or
    ran on another host, stays. Names without an owner come from code before owners were
    recorded; no current writer makes them, so they are stale too.
    """
    path = Path(path)
    if not path.parent.is_dir():
        return []
    pattern = re.compile(rf"^\.{re.escape(path.name)}\.(?:(?P<owner>pid[^.]+)\.)?{_RANDOM}\.tmp$")
    removed = []
    for entry in path.parent.iterdir():
        m = pattern.match(entry.name)
        if m is None:
            continue
        if m["owner"] is not None:
            owner = Owner.parse(m["owner"])
            if owner is None or owner.alive() is not False:
                continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        removed.append(entry)
    return removed


@contextlib.contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_dir(path: Path | str) -> Iterator[Path]:
    """Yield a temporary directory beside ``path``; swap it in for ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(path), suffix=".tmp", dir=path.parent))
    try:
        yield tmp
        if path.exists():
            shutil.rmtree(path)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)


def write_text(path: Path | str, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json(path: Path | str, data: Any) -> None:
    """Write ``data`` as indented, key-sorted JSON, atomically (stable bytes for DVC)."""
    write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def read_json(path: Path | str) -> Any:
    """Read a JSON file, naming the file in the error when it is missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err})") from err


def save_npz(path: Path | str, arrays: Mapping[str, np.ndarray]) -> None:
    """Save arrays as an uncompressed-deflate NPZ with fixed timestamps, atomically."""
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key in sorted(arrays):
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(arrays[key]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue())


def load_npz(path: Path | str, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Load an NPZ without unpickling; raise naming the file and any missing key."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: file not found")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (ValueError, OSError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path}: not a readable NPZ archive ({err})") from err
    missing = [key for key in required if key not in arrays]
    if missing:
        raise ValueError(f"{path}: missing arrays {missing}; found {sorted(arrays)}")
    return arrays
