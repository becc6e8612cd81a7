"""surfgrasp/pipeline/parallel.py: the pieces of a stage in concurrent processes, and
surfgrasp/tracking/recording.py: a worker's MLflow and trace calls replayed by its parent."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from surfgrasp.pipeline.parallel import exit_status, run_concurrently
from surfgrasp.tracking.recording import CallRecorder, recorders, replay


def piece(item: str) -> None:
    """``<kind>:<folder>``: ok writes <folder>/<pid>.ok; fail exits 3; slow sleeps, then writes."""
    kind, folder = item.split(":", 1)
    if kind == "fail":
        time.sleep(0.5)
        raise SystemExit(3)
    if kind == "slow":
        time.sleep(60)
    (Path(folder) / f"{kind}-{os.getpid()}.ok").write_text("done")


def test_every_piece_runs_in_its_own_process(tmp_path):
    run_concurrently(piece, [f"ok:{tmp_path}"] * 3, processes=2)
    done = sorted(tmp_path.glob("ok-*.ok"))
    assert len(done) == 3 and str(os.getpid()) not in {p.stem.split("-")[1] for p in done}


def test_one_process_runs_the_pieces_here_in_order(tmp_path):
    run_concurrently(piece, [f"ok:{tmp_path}"], processes=3)
    assert [p.name for p in tmp_path.glob("*.ok")] == [f"ok-{os.getpid()}.ok"]


def test_a_failing_piece_stops_the_others_and_gives_its_status(tmp_path):
    started = time.perf_counter()
    with pytest.raises(SystemExit) as err:
        run_concurrently(piece, [f"slow:{tmp_path}", f"fail:{tmp_path}"], processes=2)
    assert err.value.code == 3
    assert time.perf_counter() - started < 30  # the slow piece was stopped, not waited for
    assert not list(tmp_path.glob("slow-*.ok"))


def test_exit_status_of_a_signalled_child_is_128_plus_the_signal():
    assert exit_status(-15) == 143 and exit_status(2) == 2 and exit_status(None) == 1


def test_recorded_calls_replay_in_order_on_the_real_targets():
    run, trace, calls = recorders()
    run.log_metrics({"a": 1.0}, step=3)
    trace.step(3)
    trace.points("world/x", [[0.0, 0.0, 0.0]], radius=0.1)
    seen = []

    class Target:
        def __init__(self, name):
            self.name = name

        def __getattr__(self, method):
            return lambda *a, **k: seen.append((self.name, method, a, k))

    replay(calls, run=Target("run"), trace=Target("trace"))
    assert seen == [
        ("run", "log_metrics", ({"a": 1.0},), {"step": 3}),
        ("trace", "step", (3,), {}),
        ("trace", "points", ("world/x", [[0.0, 0.0, 0.0]]), {"radius": 0.1}),
    ]
    with pytest.raises(AttributeError):
        CallRecorder("run")._private  # noqa: B018 (private names are not recorded)
