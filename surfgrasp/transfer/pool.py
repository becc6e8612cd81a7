"""Transfer jobs on worker processes, one torch thread each.

Fitting one object is many small tensor operations (a few hundred points per candidate):
torch's intra-op threads barely help on 2 cores and, on a loaded machine, their spinning
costs far more than they gain (measured: 7 s per object with 1 thread vs 84 s with 2 on
a machine with load 10). Objects are independent and seeded one by one, so running them
on ``processes`` single-threaded workers gives the same results in the same order, at up
to ``processes`` times the throughput. Each worker loads the surface models once.
:func:`map_batches` hands a worker several jobs at a time, so that their fits can share one
optimisation (training/fitting.py ``fit_many``). A stage with several rounds of fits and lifts
(tune, auto, precision) keeps one :class:`Workers` pool for all of them: a spawned worker's
start-up (Python, torch and PyBullet imports, about 3 s) is paid once, and each worker loads a
loader's state the first time one of its jobs needs it.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
from collections.abc import Callable, Hashable, Sequence
from functools import partial
from pathlib import Path
from typing import Any, Self

import numpy as np
import torch

from surfgrasp.threads import limit_threads, set_workers

_LOADED: dict[bytes, Any] = {}  # a Workers worker's states, by pickled (loader, root)


class SnapshotRecorder:
    """A ``tracer`` for transfer_ours that records the snapshots instead of drawing them,
    so a worker can hand them back to the process that writes the trace."""

    def __init__(self):
        self.T_W_C: np.ndarray | None = None
        self.snapshots: list[tuple[int, torch.Tensor, torch.Tensor]] = []

    def __call__(self, T_W_C: np.ndarray):
        self.T_W_C = np.asarray(T_W_C)
        return self.record

    def record(self, step: int, H_A_C: torch.Tensor, alive: torch.Tensor) -> None:
        self.snapshots.append((step, H_A_C.clone(), alive.clone()))

    def replay(self, make_tracer: Callable[[np.ndarray], Callable]) -> None:
        """Draw the recorded snapshots through ``make_tracer(T_W_C)`` (e.g. a FitTracer)."""
        if self.T_W_C is None:
            return
        draw = make_tracer(self.T_W_C)
        for step, H, alive in self.snapshots:
            draw(step, H, alive)


def _set_threads(threads: int, processes: int) -> None:
    """A worker's initialiser: ``threads`` torch and BLAS threads (surfgrasp/threads.py: an
    explicit SURFGRASP_THREADS or OMP_NUM_THREADS wins), one of ``processes`` side by side."""
    set_workers(processes)
    limit_threads(threads=threads)


def _call_loaded(fn: Callable[[Any, Any], Any], loader: Callable[[Path], Any], root: str, job: Any) -> Any:
    key = pickle.dumps((loader, root))
    if key not in _LOADED:
        _LOADED[key] = loader(Path(root))
    return fn(_LOADED[key], job)


class Workers:
    """``processes`` spawned workers (``threads`` torch threads each) kept for several maps;
    started at the first map that needs them, stopped when the ``with`` block ends. Jobs are
    self-contained, so results do not depend on which worker ran what before."""

    def __init__(self, processes: int, threads: int = 1):
        self.processes, self.threads = processes, threads
        self._pool: Any = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> list:
        """``[fn(x) for x in items]`` on the workers (here for fewer than 2 items or processes);
        ``fn`` must pickle (a module-level function or a partial of one)."""
        if self.processes <= 1 or len(items) <= 1:
            return [fn(x) for x in items]
        if self._pool is None:
            ctx = mp.get_context("spawn")  # forking a process that holds torch/open3d threads is unsafe
            self._pool = ctx.Pool(
                self.processes, initializer=_set_threads, initargs=(self.threads, self.processes)
            )
        return self._pool.map(fn, items, chunksize=1)


def map_jobs(
    fn: Callable[[Any, Any], Any],
    jobs: Sequence[Any],
    loader: Callable[[Path], Any],
    root: Path,
    processes: int,
    threads: int = 1,
    workers: Workers | None = None,
) -> list:
    """``[fn(state, job) for job in jobs]`` with ``state = loader(root)``, on ``processes``
    spawned workers (``threads`` torch threads each) or, for ``processes`` <= 1, here.
    ``workers``: run on that pool instead (its processes and threads), each worker loading
    the state once. ``fn`` and ``loader`` must be module-level functions (they are pickled)."""
    call = partial(_call_loaded, fn, loader, str(root))
    if workers is not None and workers.processes > 1 and len(jobs) > 1:
        return workers.map(call, jobs)
    if processes <= 1 or len(jobs) <= 1:
        state = loader(Path(root))
        return [fn(state, j) for j in jobs]
    with Workers(min(processes, len(jobs)), threads) as own:  # a pool for this map alone
        return own.map(call, jobs)


def batches(jobs: Sequence[Any], size: int, key: Callable[[Any], Hashable] | None = None) -> list[list[int]]:
    """Job indices in chunks of at most ``size``: jobs of the same ``key`` together (in their
    order; keys in the order they first appear), each key's jobs split into consecutive chunks."""
    if size < 1:
        raise ValueError(f"batch size must be at least 1, got {size}")
    groups: dict[Hashable, list[int]] = {}
    for i, j in enumerate(jobs):
        groups.setdefault(key(j) if key is not None else None, []).append(i)
    return [g[a : a + size] for g in groups.values() for a in range(0, len(g), size)]


def map_batches(
    fn: Callable[[Any, list], list],
    jobs: Sequence[Any],
    loader: Callable[[Path], Any],
    root: Path,
    processes: int,
    size: int,
    key: Callable[[Any], Hashable] | None = None,
    threads: int = 1,
    workers: Workers | None = None,
) -> list:
    """:func:`map_jobs` with ``fn(state, chunk) -> [output per job]`` on the chunks of
    :func:`batches` (``size``, ``key``); outputs in the order of ``jobs``. The chunks do not
    depend on ``processes``, so neither do the results."""
    chunks = batches(jobs, size, key)
    done = map_jobs(fn, [[jobs[i] for i in c] for c in chunks], loader, root, processes, threads, workers)
    out: list = [None] * len(jobs)
    for c, d in zip(chunks, done):
        if len(d) != len(c):
            raise RuntimeError(f"{fn.__name__} returned {len(d)} outputs for {len(c)} jobs")
        for i, o in zip(c, d):
            out[i] = o
    return out
