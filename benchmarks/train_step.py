"""Steps/s and samples/s of one auto-decoder training step, demo vs paper model size.

demo: width 128, code 64, hyper "film", 8 shapes x 1000 samples.
paper: width 256, code 128, hyper "full" (~53 M params), 16 shapes x 2000 samples.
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=0, help="torch.set_num_threads (0: leave)")
    ap.add_argument("--demo-steps", type=int, default=50)
    ap.add_argument("--paper-steps", type=int, default=3)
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
    print(json.dumps(out))


if __name__ == "__main__":
    main()
