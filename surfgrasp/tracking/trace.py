"""Rerun traces: one .rrd file per stage, written atomically.

Entity layout: ``world/objects/<name>`` carries the object's pose (a Transform3D mapping
object-frame points into the world, i.e. ``T_W_O``), with ``mesh``, ``samples`` and
``grasps/<surface>`` below it in the object's frame. Evolving quantities use the
``step`` timeline. With tracing off (config or ``RERUN=off``) the file still exists but
holds only a note, so DVC's declared output is always there.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Self

import numpy as np

from surfgrasp.io import temp_prefix

AXIS_COLORS = np.array([[230, 40, 40], [40, 200, 40], [40, 90, 230]], dtype=np.uint8)
# Distinct colours for the aligned shapes in the trace (tab10).
PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    np.uint8,
)
TRACE_POINTS_PER_SHAPE = 1500  # surface samples drawn per aligned shape
TRACE_SPACING_M = 0.3  # objects are laid out side by side (or on a grid) this far apart [m]


@contextlib.contextmanager
def _rerun_env_cleared() -> Iterator[None]:
    saved = os.environ.pop("RERUN", None)
    try:
        yield
    finally:
        if saved is not None:
            os.environ["RERUN"] = saved


def tracing_enabled(configured: bool) -> bool:
    return configured and os.environ.get("RERUN", "").lower() not in {"off", "0", "false"}


class Trace:
    """A Rerun recording saved to ``path`` when closed (or left untouched on failure)."""

    def __init__(self, path: Path, app_id: str, enabled: bool = True):
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.enabled = tracing_enabled(enabled)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(self.path), suffix=".tmp", dir=self.path.parent)
        os.close(fd)
        self._tmp = Path(tmp)
        with _rerun_env_cleared():
            # With RERUN=off Rerun writes nothing at all; the stream stays on so the file is
            # a valid recording, and this class logs nothing but the note below.
            self.rec = rr.RecordingStream(app_id, recording_id=str(uuid.uuid4()))
            self.rec.save(str(self._tmp))
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if not self.enabled:
            self.rec.log("notes", rr.TextLog("tracing disabled (config or RERUN=off)"), static=True)

    # -- lifecycle -------------------------------------------------------------------
    def close(self, ok: bool = True) -> None:
        self.rec.flush()
        self.rec.disconnect()
        if ok:
            os.replace(self._tmp, self.path)
        else:
            self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(ok=exc_type is None)

    # -- logging ---------------------------------------------------------------------
    def step(self, step: int) -> None:
        if self.enabled:
            self.rec.set_time("step", sequence=int(step))

    def time(self, timeline: str, seconds: float) -> None:
        """Set a duration timeline (e.g. simulated time) for what is logged next."""
        if self.enabled:
            self.rec.set_time(timeline, duration=float(seconds))

    def pose(self, entity: str, T_parent_child: np.ndarray, static: bool = False) -> None:
        """Place ``entity`` in its parent by a 4x4 pose (child-frame points -> parent)."""
        if not self.enabled:
            return
        T = np.asarray(T_parent_child, dtype=np.float64)
        self.rec.log(entity, self._rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=static)

    def mesh(
        self, entity: str, vertices: np.ndarray, faces: np.ndarray, color=(180, 180, 190), static: bool = True
    ) -> None:
        if not self.enabled:
            return
        self.rec.log(
            entity,
            self._rr.Mesh3D(
                vertex_positions=np.asarray(vertices, dtype=np.float32),
                triangle_indices=np.asarray(faces, dtype=np.uint32),
                albedo_factor=[c / 255.0 for c in color] + [1.0],
            ),
            static=static,
        )

    def points(
        self,
        entity: str,
        points: np.ndarray,
        colors: np.ndarray | None = None,
        radius: float = 0.001,
        static: bool = False,
    ) -> None:
        if not self.enabled:
            return
        self.rec.log(
            entity,
            self._rr.Points3D(np.asarray(points, dtype=np.float32), colors=colors, radii=radius),
            static=static,
        )

    def frame(
        self, entity: str, T: np.ndarray, length: float = 0.03, static: bool = False, label: str | None = None
    ) -> None:
        """Draw a 4x4 pose as three axis arrows (x red, y green, z blue) in the parent frame."""
        if not self.enabled:
            return
        T = np.asarray(T, dtype=np.float64)
        origins = np.repeat(T[None, :3, 3], 3, axis=0)
        self.rec.log(
            entity,
            self._rr.Arrows3D(
                vectors=(T[:3, :3].T * length).astype(np.float32),
                origins=origins.astype(np.float32),
                colors=AXIS_COLORS,
                labels=[label, None, None] if label else None,
            ),
            static=static,
        )

    def scalar(self, entity: str, value: float) -> None:
        if self.enabled:
            self.rec.log(entity, self._rr.Scalars(float(value)))

    def text(self, entity: str, message: str, static: bool = False) -> None:
        if self.enabled:
            self.rec.log(entity, self._rr.TextLog(message), static=static)


def sdf_colors(sdf: np.ndarray, clip: float) -> np.ndarray:
    """Blue (inside) - white (surface) - red (outside) colours for signed distances."""
    t = np.clip(np.asarray(sdf) / clip, -1.0, 1.0)[:, None]
    white = np.array([245, 245, 245], dtype=np.float64)
    red = np.array([220, 40, 30], dtype=np.float64)
    blue = np.array([30, 70, 220], dtype=np.float64)
    rgb = np.where(t >= 0, white + t * (red - white), white - t * (blue - white))
    return rgb.astype(np.uint8)


def read_entities(path: Path) -> dict[str, int]:
    """Entity paths of a saved .rrd file and their row counts (for tests and checks)."""
    from rerun.chunk import RrdReader

    counts: dict[str, int] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        name = str(chunk.entity_path)
        counts[name] = counts.get(name, 0) + chunk.num_rows
    return counts
