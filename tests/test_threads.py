"""surfgrasp/threads.py: threads per process from the cores available, the processes side by
side and the fitting cap; an explicit SURFGRASP_THREADS or OMP_NUM_THREADS wins."""

from __future__ import annotations

import logging
import os

import pytest
import torch
from threadpoolctl import threadpool_info, threadpool_limits

from surfgrasp import threads
from surfgrasp.pipeline.parallel import _run_piece
from surfgrasp.transfer.pool import _set_threads


@pytest.fixture(autouse=True)
def restored():
    """Each test's torch threads, BLAS/OpenMP limits and declared workers are undone after it."""
    before = torch.get_num_threads()
    with threadpool_limits(limits=None):  # records the libraries' limits, restores them on exit
        yield
    torch.set_num_threads(before)
    threads.set_workers(1)


def _cores(monkeypatch, n: int) -> None:
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(n)), raising=False)


def _blas_threads() -> set[int]:
    return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


@pytest.mark.parametrize(
    ("cores", "workers", "uncapped"),
    [(1, 1, 1), (1, 2, 1), (1, 4, 1), (2, 1, 2), (2, 2, 1), (2, 4, 1), (8, 1, 8), (8, 2, 4), (8, 4, 2)],
)
def test_the_choice_follows_the_cores_and_the_workers(monkeypatch, cores, workers, uncapped):
    _cores(monkeypatch, cores)
    assert threads.available_cores() == cores
    assert threads.choose_threads(workers, cap=None) == uncapped
    assert threads.choose_threads(workers) == 1  # the fitting cap (FIT_THREADS) is the default
    assert threads.choose_threads(workers, cap=3) == min(uncapped, 3)


def test_without_affinity_the_machines_cores_count(monkeypatch):
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert threads.available_cores() == 6
    assert threads.choose_threads(2, cap=None) == 3


def test_declared_workers_divide_the_cores(monkeypatch):
    _cores(monkeypatch, 8)
    threads.set_workers(4)
    assert threads.choose_threads(cap=None) == 2
    assert threads.choose_threads(1, cap=None) == 8  # an explicit count wins over the declared one
    seen = []
    _run_piece(lambda item: seen.append((item, threads.choose_threads(cap=None))), 2, "rim")  # a stage piece
    assert seen == [("rim", 4)]


def test_limit_sets_torch_and_blas(monkeypatch):
    _cores(monkeypatch, 2)
    torch.set_num_threads(2)
    assert threads.limit_threads(cap=None, env={}) == 2 and torch.get_num_threads() == 2
    assert threads.limit_threads(env={}) == 1  # the fitting cap
    assert torch.get_num_threads() == 1
    assert _blas_threads() == {1}  # numpy's OpenBLAS (loaded by torch's import at the latest)
    assert threads.limit_threads(threads=2, env={}) == 2 and torch.get_num_threads() == 2  # a fixed count


def test_an_explicit_omp_setting_wins(monkeypatch):
    _cores(monkeypatch, 8)
    torch.set_num_threads(3)
    with threadpool_limits(limits=3):
        assert threads.limit_threads(env={"OMP_NUM_THREADS": "2"}) is None
        assert torch.get_num_threads() == 3 and _blas_threads() == {3}  # nothing set
        assert threads.limit_threads(threads=1, env={"OMP_NUM_THREADS": "2"}) is None


def test_surfgrasp_threads_wins_over_the_choice_and_omp(monkeypatch):
    _cores(monkeypatch, 8)
    env = {"SURFGRASP_THREADS": "2", "OMP_NUM_THREADS": "4"}
    assert threads.limit_threads(env=env) == 2 and torch.get_num_threads() == 2
    assert _blas_threads() == {2}
    assert threads.limit_threads(threads=1, env={"SURFGRASP_THREADS": "3"}) == 3


@pytest.mark.parametrize("text", ["zero", "0", "-2"])
def test_a_bad_surfgrasp_threads_is_ignored_with_a_warning(monkeypatch, caplog, text):
    _cores(monkeypatch, 8)
    with caplog.at_level(logging.WARNING, logger="surfgrasp.threads"):
        assert threads.limit_threads(cap=None, env={"SURFGRASP_THREADS": text}) == 8
    assert "SURFGRASP_THREADS" in caplog.text


def test_the_pool_initialiser_goes_through_the_choice(monkeypatch):
    _cores(monkeypatch, 8)
    monkeypatch.delenv("SURFGRASP_THREADS", raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    _set_threads(1, 2)  # Workers(2): one thread each, and one of 2 side by side
    assert torch.get_num_threads() == 1 and _blas_threads() == {1}
    assert threads.choose_threads(cap=None) == 4
    torch.set_num_threads(3)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # the user's setting: the worker keeps it
    _set_threads(1, 2)
    assert torch.get_num_threads() == 3
