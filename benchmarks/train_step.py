"""Steps/s and samples/s of one auto-decoder training step, demo vs paper model size.

demo: width 128, code 64, hyper "film", 8 shapes x 1000 samples.
paper: width 256, code 128, hyper "full" (~53 M params), 16 shapes x 2000 samples.
``--concurrent N`` (default 3; 0: skip) also times the demo step in N processes at once with
one torch thread each (how stage train runs its surfaces, surfgrasp/pipeline/parallel.py)
against one process on all threads, and prints the throughput ratio. ``film_fold``: the demo
step with the FiLM gain applied to the output (as written) against folded into the weights
(what training runs).
Prints a summary, then on the last line one JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from surfgrasp.models.config import ModelConfig, paper_model_config
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.config import TrainConfig
from surfgrasp.training.local_trainer import _Loop
from surfgrasp.training.synthetic import random_rigid, sample_shapes

SIZES = {
    "demo": (ModelConfig, 8, 1000),
    "paper": (paper_model_config, 16, 2000),
}


def time_steps(name: str, steps: int, warmup: int, device: str) -> dict:
    make_cfg, shapes, samples = SIZES[name]
    import time

    data = sample_shapes(random_rigid(shapes, 0.1, 0.03, np.random.default_rng(0)), 4 * samples, seed=0)
    g = torch.Generator().manual_seed(0)
    model = LocalSurfaceModel(make_cfg(), g).to(device)
    cfg = TrainConfig(
        total_steps=steps + warmup, batch_shapes=shapes, samples_per_shape=samples, progress_bar=False
    )
    loop = _Loop(model, data, cfg, g, torch.device(device))
    for _ in range(warmup):
        loop.one_step()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    t0 = time.perf_counter()
    for _ in range(steps):
        loop.one_step()
    if device.startswith("cuda"):
        torch.cuda.synchronize()
    dt = (time.perf_counter() - t0) / steps
    n_params = sum(p.numel() for p in model.parameters())
    return {
        "step_s": dt,
        "steps_per_s": 1.0 / dt,
        "samples_per_s": shapes * samples / dt,
        "shapes": shapes,
        "samples_per_shape": samples,
        "params": n_params,
    }


def film_fold(steps: int, device: str) -> dict:
    """Demo step time with the FiLM gain modulating the output, as written, against folded
    into per-shape weights (what training uses, models/sdf_net.py); interleaved, best of 3."""
    from surfgrasp.models import sdf_net

    fold = sdf_net._fold_gain
    best = {"unfolded": float("inf"), "folded": float("inf")}
    try:
        for _ in range(3):
            for name, so_far in best.items():
                sdf_net._fold_gain = fold if name == "folded" else (lambda p: False)
                best[name] = min(so_far, time_steps("demo", steps, warmup=2, device=device)["step_s"])
    finally:
        sdf_net._fold_gain = fold
    ratio = best["folded"] / best["unfolded"]
    return {**{f"{k}_step_s": v for k, v in best.items()}, "folded_over_unfolded": ratio}


def _one_thread_demo_step(steps: int) -> float:
    torch.set_num_threads(1)
    return time_steps("demo", steps, warmup=2, device="cpu")["step_s"]


def concurrent_throughput(n: int, steps: int) -> dict:
    """Demo training steps per second: ``n`` one-thread processes at once vs one process on
    all threads (measured here, one after the other)."""
    import multiprocessing as mp

    alone = time_steps("demo", steps, warmup=2, device="cpu")["step_s"]
    with mp.get_context("spawn").Pool(n) as pool:
        each = pool.map(_one_thread_demo_step, [steps] * n)
    together = n / max(each)  # steps/s of all n, the slowest one setting the pace
    return {
        "processes": n,
        "alone_step_s": alone,
        "alone_threads": torch.get_num_threads(),
        "concurrent_step_s": each,
        "throughput_ratio": together * alone,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=0, help="torch.set_num_threads (0: leave)")
    ap.add_argument("--demo-steps", type=int, default=50)
    ap.add_argument("--paper-steps", type=int, default=3)
    ap.add_argument("--concurrent", type=int, default=3, help="processes at once (0: skip)")
    args = ap.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    out = {"device": args.device, "threads": torch.get_num_threads()}
    for name, steps in (("demo", args.demo_steps), ("paper", args.paper_steps)):
        r = time_steps(name, steps, warmup=2, device=args.device)
        out[name] = r
        print(
            f"{name:5s}: {r['params'] / 1e6:6.2f} M params, {r['step_s'] * 1e3:8.1f} ms/step, "
            f"{r['samples_per_s']:9.0f} samples/s ({r['shapes']} x {r['samples_per_shape']})"
        )
    out["paper_over_demo_step_time"] = out["paper"]["step_s"] / out["demo"]["step_s"]
    out["demo_2000_steps_s"] = 2000 * out["demo"]["step_s"]
    print(
        f"paper/demo step time: {out['paper_over_demo_step_time']:.1f}x; "
        f"2000 demo steps: {out['demo_2000_steps_s']:.0f} s"
    )
    f = film_fold(args.demo_steps, args.device)
    out["film_fold"] = f
    print(
        f"demo step, FiLM gain on the output: {f['unfolded_step_s'] * 1e3:.1f} ms; folded into the "
        f"weights: {f['folded_step_s'] * 1e3:.1f} ms ({f['folded_over_unfolded']:.2f}x)"
    )
    if args.concurrent > 0 and args.device == "cpu":
        c = concurrent_throughput(args.concurrent, args.demo_steps)
        out["concurrent"] = c
        print(
            f"{c['processes']} one-thread trainings at once: {max(c['concurrent_step_s']) * 1e3:.1f} ms/step "
            f"each, against {c['alone_step_s'] * 1e3:.1f} ms/step alone on {c['alone_threads']} threads: "
            f"{c['throughput_ratio']:.2f}x the steps per second"
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
