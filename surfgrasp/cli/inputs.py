"""Checks of the files the CLI reads: meshes, point clouds, grasp JSON, scans.

Every refusal is a CliError (exit status 2) of one line naming the file, the value and what
is allowed. Meshes are checked here, before the repair, V-HACD and PyBullet code sees them:
a zero or negative scale, a mesh in millimetres or a multi-million-face mesh would crash or
stall it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from surfgrasp.cli.common import CliError, one_line

if TYPE_CHECKING:
    from surfgrasp.config.inputs import InputLimits
    from surfgrasp.objects.spec import ObjectModel

# Scale factors suggested when a file's size looks like other units than metres.
UNIT_HINTS = ((1.0, "metres"), (0.001, "millimetres"), (0.01, "centimetres"), (0.0254, "inches"))
ROTATION_TOL = 1e-4  # grasp rotations: max |R^T R - I| entry and |det R - 1| (JSON keeps 8 decimals)
BOTTOM_ROW_TOL = 1e-6
MIN_POINTS = 10  # transfer.cloud.check_cloud's minimum


def _size_words(ext: np.ndarray) -> str:
    return f"{float(ext[2]):.3g} m tall and {float(max(ext[0], ext[1])):.3g} m wide"


def _units_hint(raw_size: float, scale: float | None, lim: InputLimits, what: str) -> str:
    """'; did you mean --scale 0.001 (millimetres)?' when some unit brings the size in range."""
    for factor, unit in UNIT_HINTS:
        if factor == (scale or 1.0):
            continue
        if lim.min_object_size_m <= raw_size * factor <= lim.max_object_size_m:
            if what:
                return f"; did you mean {what} {factor:g} ({unit})?"
            return f"; is it in {unit}? the CLI reads metres (multiply the points by {factor:g})"
    return ""


def check_size(
    source: str, ext: np.ndarray, scale: float | None, lim: InputLimits, noun: str, hint_option: str
) -> None:
    """The largest side of an object (metres) within the configured range, else a units hint."""
    size = float(np.max(ext))
    if lim.min_object_size_m <= size <= lim.max_object_size_m:
        return
    raw = size / (scale or 1.0)
    scaled = f" with --scale {scale:g}" if scale else ""
    hint = _units_hint(raw, scale, lim, hint_option)
    raise CliError(
        f"{source}: the {noun} is {_size_words(ext)}{scaled}; objects must measure "
        f"{lim.min_object_size_m:g} to {lim.max_object_size_m:g} m along their largest side "
        f"(inputs.min_object_size_m / max_object_size_m){hint}"
    )


# -- meshes -------------------------------------------------------------------------------
def check_mesh(path: Path, scale: float | None, lim: InputLimits) -> Path:
    """The mesh file behind ``path`` (a file or a ShapeNet folder), checked: readable,
    a supported format, faces present and at most ``lim.max_mesh_faces``, finite vertices,
    a plausible size in metres. The mesh is read once here, without processing."""
    from surfgrasp.objects.external import SUPPORTED_SUFFIXES, read_mesh, resolve_path

    if not path.exists():
        raise CliError(f"{path}: no such mesh file")
    try:
        file = resolve_path(path)
    except FileNotFoundError as err:  # a folder without the ShapeNet layout
        raise CliError(f"{path}: not a mesh file (a folder needs models/model_normalized.obj)") from err
    except ValueError as err:
        raise CliError(
            f"{path}: unsupported mesh format '{path.suffix}' (use {', '.join(SUPPORTED_SUFFIXES)})"
        ) from err
    if not os.access(file, os.R_OK):
        raise CliError(f"{file}: mesh file is not readable (permission denied)")
    if file.stat().st_size == 0:
        raise CliError(f"{file}: the mesh file is empty (0 bytes)")
    try:
        mesh = read_mesh(file)
    except ValueError as err:
        raise CliError(one_line(str(err))) from err
    if len(mesh.faces) > lim.max_mesh_faces:
        raise CliError(
            f"{file}: {len(mesh.faces):,} faces exceed the limit of {lim.max_mesh_faces:,} "
            "(inputs.max_mesh_faces); simplify the mesh first (e.g. quadric decimation in "
            "MeshLab or Blender's Decimate modifier)"
        )
    verts = np.asarray(mesh.vertices)
    if not np.isfinite(verts).all():
        bad = int((~np.isfinite(verts).all(1)).sum())
        raise CliError(f"{file}: {bad} mesh vertices are NaN or infinite")
    used = verts[np.unique(mesh.faces)]
    check_size(str(file), np.ptp(used, axis=0) * (scale or 1.0), scale, lim, "mesh", "--scale")
    return file


def load_mesh_file(file: Path, scale: float | None) -> ObjectModel:
    """A mesh that passed :func:`check_mesh` as an ObjectModel placed like every test object:
    repaired if needed, upright, lowest point at z = 0, footprint centred at the origin,
    V-HACD collision parts."""
    from surfgrasp.objects.external import load_external

    try:
        return load_external(file, scale=scale)
    except (FileNotFoundError, ValueError) as err:  # unrepairable: open, flat or degenerate
        raise CliError(one_line(str(err))) from err


# -- point clouds -------------------------------------------------------------------------
# bytes of the scalar types a PLY or PCD header names
_PLY_SIZES = {
    **dict.fromkeys(("char", "uchar", "int8", "uint8"), 1),
    **dict.fromkeys(("short", "ushort", "int16", "uint16"), 2),
    **dict.fromkeys(("int", "uint", "float", "int32", "uint32", "float32"), 4),
    **dict.fromkeys(("double", "float64"), 8),
}
_HEADER_MAX_BYTES = 65536


def _read_header(path: Path, end: bytes) -> tuple[list[str], int] | None:
    """(header lines, header bytes) of a PLY or PCD file; None if no ``end`` line is found."""
    with open(path, "rb") as f:
        head = f.read(_HEADER_MAX_BYTES)
    lines, offset = [], 0
    for raw in head.split(b"\n"):
        offset += len(raw) + 1
        line = raw.decode("ascii", "replace").strip()
        lines.append(line)
        if line.split(" ", 1)[0] == end.decode():
            return lines, offset
    return None


def check_cloud_file(path: Path, max_points: int) -> None:
    """A PLY or PCD file holds the points its header declares: Open3D pads a truncated file
    with (0, 0, 0) points instead of refusing it, and a fit on them gives a wrong grasp. A
    header declaring more than ``max_points`` is left to read_cloud, which refuses it."""
    suffix = path.suffix.lower()
    if suffix not in (".ply", ".pcd") or not path.is_file():
        return
    found = _read_header(path, b"end_header" if suffix == ".ply" else b"DATA")
    if found is None:
        return  # not a header Open3D reads either: read_cloud names the problem
    lines, header_bytes = found
    words = [ln.split() for ln in lines if ln]
    if suffix == ".ply":
        fmt = next((w[1] for w in words if w[0] == "format" and len(w) > 1), "")
        count, sizes, in_vertex = None, [], False
        for w in words:
            if w[0] == "element":
                in_vertex = len(w) == 3 and w[1] == "vertex"
                if in_vertex and w[2].isdigit():
                    count = int(w[2])
            elif w[0] == "property" and in_vertex:
                sizes.append(None if w[1] == "list" else _PLY_SIZES.get(w[1]))
        kind = "vertices"
        ascii_data = fmt == "ascii"
    else:
        fields = {w[0]: w[1:] for w in words}
        count = int(fields["POINTS"][0]) if fields.get("POINTS", [""])[0].isdigit() else None
        sizes = [int(a) * int(b) for a, b in zip(fields.get("SIZE", []), fields.get("COUNT", []))]
        kind = "points"
        ascii_data = fields.get("DATA", [""])[0] == "ascii"
        if fields.get("DATA", [""])[0] == "binary_compressed":
            return
    if count is None or count > max_points or not sizes or None in sizes:
        return
    if ascii_data:
        with open(path, "rb") as f:
            f.seek(header_bytes)
            held = sum(1 for line in f if line.strip())
        short = held < count
    else:
        held = max(0, path.stat().st_size - header_bytes) // sum(int(b or 0) for b in sizes)
        short = held < count
    if short:
        raise CliError(
            f"{path}: truncated {suffix[1:].upper()} file: its header declares {count} {kind}, "
            f"the file holds {held}"
        )


def check_depth_image(path: Path, lim: InputLimits) -> None:
    """A --depth PNG's size from its header (nothing decoded yet) within the pixel limit."""
    from PIL import Image

    try:
        with Image.open(path) as img:
            width, height = img.size
    except FileNotFoundError:
        return  # the scene reader names a missing file
    except (OSError, ValueError, Image.DecompressionBombError) as err:
        raise CliError(f"{path}: unreadable depth image ({one_line(str(err))})") from err
    if width * height > lim.max_depth_pixels:
        raise CliError(
            f"{path}: the depth image is {width} x {height} = {width * height:,} pixels, above the "
            f"limit of {lim.max_depth_pixels:,} (inputs.max_depth_pixels)"
        )


def read_user_cloud(path: Path, max_points: int, lim: InputLimits) -> np.ndarray:
    """A cloud file (PLY, PCD, NPY) as (N, 3) float64, checked: count, shape, finite, size,
    and that a PLY or PCD file is not cut short (:func:`check_cloud_file`)."""
    from surfgrasp.transfer.cloud import CloudError, check_cloud, read_cloud

    check_cloud_file(path, max_points)  # before Open3D reads it (and warns)
    try:
        pts = check_cloud(read_cloud(path, max_points), max_points, str(path))
    except CloudError as err:
        raise CliError(one_line(str(err))) from err
    check_size(str(path), np.ptp(pts, axis=0), None, lim, "cloud", "")
    return pts


def check_scan(
    points: np.ndarray, mesh: Path, yaw_deg: float, max_points: int, height_m: float
) -> np.ndarray:
    """The merged scan of a mesh, usable for transfer; an empty or tiny scan names the mesh."""
    from surfgrasp.transfer.cloud import CloudError, check_cloud

    n = len(points)
    if n < MIN_POINTS:
        raise CliError(
            f"{mesh}: the scan at yaw {yaw_deg:g} deg holds {n} points (at least {MIN_POINTS} "
            f"needed); the object ({height_m:.3g} m tall) is outside the cameras' view or too "
            "small or thin to see; check --scale"
        )
    try:
        return check_cloud(points, max_points, f"{mesh} (scan)")
    except CloudError as err:
        raise CliError(one_line(str(err))) from err


# -- grasp JSON ---------------------------------------------------------------------------
def read_grasp(path: Path, max_opening_m: float) -> tuple[np.ndarray, float]:
    """(T_world_grasp, opening_m) of a grasp JSON as `surfgrasp transfer` writes it, checked:
    a finite rigid 4x4 pose (rotation orthonormal with det +1, bottom row [0, 0, 0, 1]) and
    an opening in (0, max_opening_m]."""
    if not path.is_file():
        raise CliError(f"{path}: no such grasp file")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        T = np.asarray(data["T_world_grasp"], dtype=float)
        raw_opening = data["opening_m"]
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise CliError(f"{path}: not valid JSON ({err})") from err
    except (KeyError, TypeError, ValueError) as err:
        raise CliError(
            f"{path}: not a grasp JSON with T_world_grasp (4x4) and opening_m ({type(err).__name__}: {err})"
        ) from err
    if T.shape != (4, 4):
        raise CliError(f"{path}: T_world_grasp must be a 4x4 matrix, got shape {T.shape}")
    if not np.isfinite(T).all():
        raise CliError(f"{path}: T_world_grasp has {int((~np.isfinite(T)).sum())} NaN or infinite entries")
    if np.abs(T[3] - [0, 0, 0, 1]).max() > BOTTOM_ROW_TOL:
        raise CliError(
            f"{path}: T_world_grasp's bottom row is {T[3].tolist()}; a rigid pose has [0, 0, 0, 1]"
        )
    R = T[:3, :3]
    ortho = float(np.abs(R.T @ R - np.eye(3)).max())
    if ortho > ROTATION_TOL:
        raise CliError(
            f"{path}: T_world_grasp's rotation is not orthonormal (max |R^T R - I| = {ortho:.3g}, "
            f"tolerance {ROTATION_TOL:g})"
        )
    det = float(np.linalg.det(R))
    if abs(det - 1.0) > ROTATION_TOL:
        raise CliError(
            f"{path}: T_world_grasp's rotation has determinant {det:.3g} (a reflection); "
            "a rotation has det +1"
        )
    if isinstance(raw_opening, bool) or not isinstance(raw_opening, (int, float)):
        raise CliError(f"{path}: opening_m must be a number in metres, got {raw_opening!r}")
    opening = float(raw_opening)
    if not (np.isfinite(opening) and 0 < opening <= max_opening_m):
        raise CliError(
            f"{path}: opening_m = {opening:g} m is not allowed; the hand opens to (0, {max_opening_m:g}] m"
        )
    return T, opening
