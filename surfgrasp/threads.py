"""How many threads torch (intra-op) and BLAS/OpenMP use in a process: no collapse under load.

Fitting is many small tensor operations: on 2 cores torch's threads barely help, and while
other work holds the cores their spinning costs far more than they gain (issue 39: `surfgrasp
try` on a real mug spent 77 s in its transfer beside a job that kept both cores busy, 11 s
with ``OMP_NUM_THREADS=1``). :func:`limit_threads` gives each process
``cores available // processes side by side`` threads (at least 1), at most ``cap``:
:data:`FIT_THREADS` (1) where the work is fitting, no cap elsewhere. It sets torch's threads
and, through threadpoolctl, those of every BLAS and OpenMP library loaded so far.

An explicit environment setting wins: ``SURFGRASP_THREADS=N`` gives every process N threads
(stages, the CLI and the worker pools alike); with ``OMP_NUM_THREADS`` set (and no
``SURFGRASP_THREADS``) nothing is set here, and torch and the BLAS libraries read it
themselves. Where a config fixes a thread count (``train.torch_threads``, ``align.torch_threads``,
``ndf.train.torch_threads``, precision's one thread for timing) that code sets it afterwards,
as before. A leaf module: it imports nothing from surfgrasp, and torch only when it applies.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping

log = logging.getLogger(__name__)

THREADS_ENV = "SURFGRASP_THREADS"  # N: every process uses N threads (wins over the choice)
OMP_ENV = "OMP_NUM_THREADS"  # set: nothing is set here (torch and BLAS read it themselves)
FIT_THREADS = 1  # the cap for fitting and transfer, where threads do not pay

_workers = 1  # processes of this kind running side by side (set_workers, in a worker)


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity; else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):  # no sched_getaffinity (macOS, Windows)
        return os.cpu_count() or 1


def set_workers(n: int) -> None:
    """Declare this process one of ``n`` running side by side (a pool's worker, a stage's
    piece): later :func:`choose_threads` calls without ``workers`` divide the cores by it."""
    global _workers
    _workers = max(1, int(n))


def choose_threads(
    workers: int | None = None, cap: int | None = FIT_THREADS, cores: int | None = None
) -> int:
    """``cores // workers`` (at least 1), at most ``cap`` (None: no cap). ``workers`` None:
    as :func:`set_workers` declared (1 unless it did); ``cores`` None: :func:`available_cores`."""
    cores = available_cores() if cores is None else cores
    workers = _workers if workers is None else workers
    n = max(1, cores // max(1, workers))
    return n if cap is None else max(1, min(n, cap))


def env_threads(env: Mapping[str, str] | None = None) -> int | None:
    """``SURFGRASP_THREADS`` as a positive count; None when it is unset or not one (a warning)."""
    text = (os.environ if env is None else env).get(THREADS_ENV, "").strip()
    if not text:
        return None
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        log.warning("%s=%r is not a positive integer; ignored", THREADS_ENV, text)
        return None
    return n


def limit_threads(
    workers: int | None = None,
    cap: int | None = FIT_THREADS,
    threads: int | None = None,
    env: Mapping[str, str] | None = None,
) -> int | None:
    """Set this process's torch and BLAS/OpenMP threads; returns the count set, None if none.

    The count: ``SURFGRASP_THREADS`` when set; else nothing when ``OMP_NUM_THREADS`` is set;
    else ``threads`` when given (a caller's fixed count), else :func:`choose_threads`
    (``workers``, ``cap``). ``env``: the environment to read (default ``os.environ``)."""
    env = os.environ if env is None else env
    n = env_threads(env)
    if n is None:
        if env.get(OMP_ENV, "").strip():
            return None
        n = threads if threads is not None and threads > 0 else choose_threads(workers, cap)
    import torch
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=n)  # BLAS and OpenMP libraries loaded by now (not a context: it stays)
    torch.set_num_threads(n)
    return n
