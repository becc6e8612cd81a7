"""Independent pieces of one DVC stage in concurrent processes.

DVC runs the stages of a pipeline one after the other, and a small model's training step
uses a second core poorly (measured on the demo handle model: 0.090 s per step on 1 thread,
0.061 s on 2, so 1.5x for twice the cores). Stages that train several independent models
(``train``: one per surface; ``train_ablation``) therefore run each model in its own
spawned process with one torch thread: on 2 cores three such trainings finish together in
about 1.5x the time of one, where one after the other on 2 threads takes 2x. Each piece
opens its own stage session (MLflow run, trace, metrics file), exactly as it would alone,
and with a fixed thread count its result does not depend on how many run beside it.

A piece that fails stops the others (SIGTERM: they end their MLflow runs as KILLED and
drop their temporaries) and its exit status becomes the stage's; Ctrl-C or SIGTERM of the
stage does the same to every running piece.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait

from surfgrasp.threads import set_workers

log = logging.getLogger(__name__)

JOIN_TIMEOUT_S = 30.0  # after SIGTERM, how long a piece may take to unwind before SIGKILL
INTERRUPT_GRACE_S = 10.0  # after Ctrl-C, how long a piece may take to unwind before SIGTERM


def exit_status(exitcode: int | None) -> int:
    """A child's exit code as a shell status: ``-N`` (killed by signal N) -> 128 + N."""
    if exitcode is None:
        return 1
    return 128 - exitcode if exitcode < 0 else exitcode


def _stop(procs: list) -> None:
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(JOIN_TIMEOUT_S)
        if p.is_alive():
            p.kill()
            p.join()


def _run_piece(target: Callable[[str], None], side_by_side: int, item: str) -> None:
    """A spawned piece: one of ``side_by_side`` processes, so its stage session divides the
    cores by that (surfgrasp/threads.py; a config's fixed thread count still wins)."""
    set_workers(side_by_side)
    target(item)


def run_concurrently(target: Callable[[str], None], items: Sequence[str], processes: int) -> None:
    """``target(item)`` for every item, at most ``processes`` at a time in spawned processes
    (``processes`` <= 1 or a single item: one after the other in this process).

    ``target`` must be a module-level function (it is pickled). Raises SystemExit with the
    first failing piece's status; the other pieces are stopped.
    """
    items = list(items)
    if processes <= 1 or len(items) <= 1:
        for item in items:
            target(item)
        return
    ctx = mp.get_context("spawn")  # forking a process that holds torch threads is unsafe
    todo, running = list(items), {}
    try:
        while todo or running:
            while todo and len(running) < processes:
                item = todo.pop(0)
                p = ctx.Process(
                    target=_run_piece, args=(target, min(processes, len(items)), item), name=f"piece-{item}"
                )
                p.start()
                running[p.sentinel] = (item, p)
            for sentinel in wait(list(running)):
                item, p = running.pop(sentinel)
                p.join()
                if p.exitcode != 0:
                    status = exit_status(p.exitcode)
                    log.error("%s failed (exit status %d); stopping the others", item, status)
                    _stop([q for _, q in running.values()])
                    running.clear()
                    raise SystemExit(status)
                log.info("%s done", item)
    except KeyboardInterrupt:  # from a terminal the pieces got SIGINT too: let them unwind first
        procs = [p for _, p in running.values()]
        for p in procs:
            p.join(INTERRUPT_GRACE_S)
        _stop(procs)
        raise
    except BaseException:
        _stop([p for _, p in running.values()])
        raise
