"""Record calls on an MLflow run or a trace in a worker process and replay them in the
process that owns the real one (a worker cannot write the stage's single trace file).

    run, trace, calls = recorders()            # in the worker: stand-ins for both
    monitor = SomeMonitor(run=run, trace=trace)  # its calls are recorded into ``calls``
    ...                                          # ``calls`` travels back with the result
    replay(calls, run=real_run, trace=real_trace)  # in the parent, in the recorded order

A recorder answers every method call with None and keeps ``(target, name, args, kwargs)``;
the arguments (arrays, numbers, strings, trimesh meshes) must pickle.
"""

from __future__ import annotations

from typing import Any

Call = tuple[str, str, tuple, dict]


class CallRecorder:
    """Stands in for a run (``target="run"``) or a trace (``target="trace"``); both can share
    one ``calls`` list so that their relative order is kept."""

    def __init__(self, target: str, calls: list[Call] | None = None):
        self._target = target
        self.calls: list[Call] = [] if calls is None else calls

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)

        def record(*args: Any, **kwargs: Any) -> None:
            self.calls.append((self._target, name, args, kwargs))

        return record


def recorders() -> tuple[CallRecorder, CallRecorder, list[Call]]:
    """A run recorder and a trace recorder writing to one shared list: (run, trace, calls)."""
    calls: list[Call] = []
    return CallRecorder("run", calls), CallRecorder("trace", calls), calls


def replay(calls: list[Call], **targets: Any) -> None:
    """Make the recorded calls on the real objects, e.g. ``replay(calls, run=run, trace=trace)``."""
    for target, name, args, kwargs in calls:
        getattr(targets[target], name)(*args, **kwargs)
