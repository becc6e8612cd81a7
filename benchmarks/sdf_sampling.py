"""Samples per second of surfgrasp's SDF sampler vs trimesh.proximity.signed_distance.

Both evaluate the same query points on the same generated mug in this run. Targets
(issue 2): ratio >= 100x, and 250k samples of a mug in under 1 s on 2 cores.
The last line is one JSON object with the figures.

    python benchmarks/sdf_sampling.py [--samples 250000] [--trimesh-samples 2000]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import trimesh

from surfgrasp.objects.registry import generate_object
from surfgrasp.sdf.sampler import MeshSdf, SampleSpec, sample_sdf


def best_of(repeats: int, fn) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=250_000)
    parser.add_argument("--trimesh-samples", type=int, default=2_000, help="trimesh is slow: fewer points")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    mesh = generate_object("mug", seed=0).mesh
    spec = SampleSpec(args.samples, 0.94, 0.0025, 15.0, 0.1, 20_000, 3)
    full = best_of(args.repeats, lambda: sample_sdf(mesh, spec, np.random.default_rng(0)))
    points = sample_sdf(mesh, spec, np.random.default_rng(0)).points
    sdf = MeshSdf(mesh, spec.sign_rays)
    ours = best_of(args.repeats, lambda: sdf(points))
    subset = points[: args.trimesh_samples]
    theirs = best_of(1, lambda: trimesh.proximity.signed_distance(mesh, subset))

    ours_rate = len(points) / ours
    theirs_rate = len(subset) / theirs
    print(f"mug: {len(mesh.faces)} faces")
    print(f"surfgrasp sampler (draw + SDF), {len(points)} samples: {full:.3f} s")
    print(f"surfgrasp SDF only: {ours_rate:,.0f} samples/s")
    print(f"trimesh signed_distance: {theirs_rate:,.0f} samples/s ({len(subset)} samples)")
    print(f"ratio: {ours_rate / theirs_rate:,.0f}x")
    print(
        json.dumps(
            {
                "faces": len(mesh.faces),
                "samples": len(points),
                "sampler_total_s": round(full, 4),
                "ours_samples_per_s": round(ours_rate, 1),
                "trimesh_samples_per_s": round(theirs_rate, 1),
                "ratio": round(ours_rate / theirs_rate, 1),
                "target_ratio": 100,
                "target_total_s": 1.0,
            }
        )
    )


if __name__ == "__main__":
    main()
