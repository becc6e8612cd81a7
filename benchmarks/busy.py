"""The batched fit on a busy machine: torch's default threads vs surfgrasp/threads.py's choice.

Issue 39: `surfgrasp try` spent 77 s in its transfer while another job kept both cores busy,
11 s with ``OMP_NUM_THREADS=1``. This times stage transfer's fitting (``fit_many``: ``--objects``
synthetic clouds, 12 candidates each, the project's ``transfer.fit``, the untrained demo-size
model, as ``benchmarks/transfer.py --objects``) quietly and then beside ``--busy`` busy-loop
processes (default: one per core available; started and killed here), once on torch's default
threads and once on the project's choice (``threads.limit_threads``: one thread for fitting).
Each figure is the median of ``--repeats`` fits. Target: the choice busy within 2x of quiet.
For reference, a single-threaded pure-Python loop is timed in both conditions: its ratio is
what sharing the cores costs by itself (1.5x for one process beside two loops on two idle cores).
Last line: one JSON object (times in s, ratios busy / quiet).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from surfgrasp import threads
from surfgrasp.artifacts import find_root
from surfgrasp.config.compose import load_params
from surfgrasp.models.config import ModelConfig
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.config import FitConfig
from surfgrasp.training.fitting import FitProblem, PerturbConfig, fit_many, perturb_candidates
from surfgrasp.training.synthetic import surface_points

BUSY_LOOP = "while True: pass"


def problem(seed: int) -> FitProblem:
    """12 perturbed candidates on the synthetic cloud of ``seed`` (as benchmarks/transfer.py)."""
    cloud = surface_points(2000, np.random.default_rng(seed), extent=0.9)
    pert = PerturbConfig(se3_std=0.2, scale_min=0.5, scale_max=2.0)
    T, s0 = perturb_candidates(torch.eye(4)[None].expand(12, 4, 4), pert, torch.Generator().manual_seed(seed))
    return FitProblem(cloud, T, torch.Generator().manual_seed(seed), s0)


def time_fit(model: LocalSurfaceModel, objects: int, cfg: FitConfig, repeats: int) -> float:
    """Median wall time [s] of fitting ``objects`` clouds in one optimisation (``fit_many``)."""
    times = []
    for _ in range(repeats):
        problems = [problem(i) for i in range(objects)]
        t0 = time.perf_counter()
        fit_many(model, problems, cfg)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def time_loop(repeats: int, n: int = 5_000_000) -> float:
    """Median wall time [s] of a single-threaded pure-Python loop: what sharing the cores
    alone costs (the floor of any busy / quiet ratio on this machine)."""
    times = []
    for _ in range(repeats):
        t0, total = time.perf_counter(), 0
        for i in range(n):
            total += i
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def measure(model, objects: int, cfg: FitConfig, repeats: int, modes: dict[str, int]) -> dict[str, float]:
    """Seconds per fit for each mode (its torch and BLAS thread count), and of the loop."""
    out = {}
    for name, n in modes.items():
        threads.limit_threads(threads=n, env={})
        out[name] = time_fit(model, objects, cfg, repeats)
    out["python_loop"] = time_loop(repeats)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--objects", type=int, default=4, help="clouds fitted in one optimisation")
    ap.add_argument("--repeats", type=int, default=3, help="median of N")
    ap.add_argument("--busy", type=int, default=0, help="busy-loop processes (0: one per core available)")
    ap.add_argument("--params", default="", help="params.yaml of transfer.fit (default: the project's)")
    args = ap.parse_args()
    cfg = load_params(Path(args.params) if args.params else find_root(Path(__file__).parent) / "params.yaml")
    cfg = cfg.transfer.fit
    busy = args.busy or threads.available_cores()
    modes = {"default": torch.get_num_threads(), "chosen": threads.choose_threads()}
    model = LocalSurfaceModel(ModelConfig(), torch.Generator().manual_seed(0))
    fit_many(model, [problem(0)], cfg)  # warm-up
    load = os.getloadavg()[0]
    quiet = measure(model, args.objects, cfg, args.repeats, modes)
    procs = [subprocess.Popen([sys.executable, "-c", BUSY_LOOP]) for _ in range(busy)]
    try:
        time.sleep(0.5)  # the loops running before the clock starts
        loaded = measure(model, args.objects, cfg, args.repeats, modes)
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()
    ratio = {k: loaded[k] / quiet[k] for k in quiet}
    for k in quiet:
        what = f"{modes[k]} threads" if k in modes else "1 thread"
        print(
            f"{k:11s} ({what}): {quiet[k]:6.2f} s quiet, {loaded[k]:6.2f} s beside {busy} busy loops "
            f"({ratio[k]:.2f}x)"
        )
    out = {
        "cores": threads.available_cores(),
        "busy_processes": busy,
        "load_before": round(load, 2),
        "objects": args.objects,
        "candidates": 12,
        "steps": cfg.steps,
        "repeats": args.repeats,
        "threads": modes,
        "quiet_s": quiet,
        "busy_s": loaded,
        "busy_over_quiet": ratio,
        "chosen_busy_over_default_quiet": loaded["chosen"] / quiet["default"],
        "target_met": ratio["chosen"] <= 2.0,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
