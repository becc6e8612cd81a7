"""Wall time of the batched fitting (inference) optimisation vs the number of candidates.

Uses the demo model size (untrained: the cost does not depend on the weights) and the
synthetic handle cloud. Prints a summary, then on the last line one JSON object.
``--ndf-starts K`` (default 8; 0: skip) also times NDF's pose optimisation (docs/ndf.md) with
K starts in one batch on the same cloud, at the configured NDF sizes, beside ours with K
candidates (the paper's timing claim: ours 4.62 s for 8 candidates, NDF 62.2 s for 8 poses),
and one pose step with the loss on the concatenated descriptors against the layer-by-layer
loss the transfer uses (``ndf.pose_step``).
Target: 12 candidates < 2 s on 2 CPU cores, and t(48) <= 2 t(12); pruning
(``--prune-after N --keep k``: all candidates for N steps, then the best k) gets there.

``--objects N``: instead, the throughput of stage transfer's fitting: N synthetic objects,
12 candidates each, with the project's ``transfer.fit`` (params.yaml), on ``--processes``
single-threaded workers (surfgrasp/transfer/pool.py) and, for comparison, in this process
with ``--threads``; each object fitted alone, then as the stages fit them, ``--batch``
objects (default ``transfer.batch_objects``) in one optimisation (``fit_many``). Target:
about 0.5 s per object on 2 cores (Table 3's ~600 trials per method). Last line: one JSON
object.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from surfgrasp.models.config import ModelConfig
from surfgrasp.models.local_surface import LocalSurfaceModel
from surfgrasp.training.config import FitConfig
from surfgrasp.training.fitting import FitProblem, PerturbConfig, fit_candidates, fit_many, perturb_candidates
from surfgrasp.training.synthetic import surface_points


def _root():
    """The project's root (this script's repository)."""
    from pathlib import Path

    from surfgrasp.artifacts import find_root

    return find_root(Path(__file__).resolve().parent)


def _params(params: str):
    """The composed config at ``params``, or the project's params.yaml when empty."""
    from pathlib import Path

    from surfgrasp.config.compose import load_params

    return load_params(Path(params) if params else _root() / "params.yaml")


def bench_ndf(cloud: np.ndarray, starts: int, params: str, repeats: int) -> float:
    """Best-of-``repeats`` wall time [s] of one NDF transfer with ``starts`` starts, at the
    sizes of ``params`` (a composed params.yaml); untrained weights, as for ours."""
    from dataclasses import replace

    from surfgrasp.ndf.model import NdfNet
    from surfgrasp.transfer.ndf import encode_demo, transfer_ndf

    ndf = _params(params).ndf
    cfg = replace(ndf.transfer, starts=starts)
    torch.manual_seed(0)
    net = NdfNet(ndf.model).eval()
    cloud_m = np.asarray(cloud, np.float64) * 0.07  # model units of ours -> metres (a 7 cm mug radius)
    T_O_G = np.eye(4)
    T_O_G[:3, 3] = cloud_m.mean(0)
    demo = encode_demo(net, cloud_m, T_O_G, 0.04, "handle", cfg, seed=0)
    return min(
        transfer_ndf(net, demo, cloud_m, cfg, torch.Generator().manual_seed(0), 0.05).time_s
        for _ in range(repeats)
    )


def bench_ndf_loss(starts: int, params: str, steps: int = 100) -> dict:
    """ms per pose step (loss and backward, ``starts`` x the configured query points) of the
    loss as written, the mean of the concatenated descriptors' absolute difference, and of
    the layer-by-layer ``descriptor_l1`` that the transfer uses; interleaved, best of 3."""
    import time

    from surfgrasp.ndf.model import NdfNet

    ndf = _params(params).ndf
    torch.manual_seed(0)
    net = NdfNet(ndf.model).eval().requires_grad_(False)
    with torch.no_grad():
        z = net.encode(torch.randn(1, 256, 3) * 0.4).expand(starts, -1, -1)
        q0 = torch.randn(starts, ndf.transfer.query_points, 3) * 0.3
        target = net.decode(z[:1], q0[:1] * 1.1)[1][0]

    def written(q):
        return (net.decode(z, q)[1] - target).abs().mean(dim=(1, 2))

    def layerwise(q):
        return net.descriptor_l1(z, q, target)

    best = {"concatenated": float("inf"), "layerwise": float("inf")}
    for _ in range(3):
        for name, loss in (("concatenated", written), ("layerwise", layerwise)):
            t = torch.zeros(starts, 1, 3, requires_grad=True)
            start = time.perf_counter()
            for _ in range(steps):
                loss(q0 + t).sum().backward()
            best[name] = min(best[name], (time.perf_counter() - start) / steps * 1e3)
    ratio = best["layerwise"] / best["concatenated"]
    return {**{f"{k}_ms": v for k, v in best.items()}, "layerwise_over_concatenated": ratio}


def _throughput_model(root) -> LocalSurfaceModel:
    return LocalSurfaceModel(ModelConfig(), torch.Generator().manual_seed(0))


def _throughput_problem(seed: int) -> FitProblem:
    """12 perturbed candidates on the synthetic cloud of ``seed``."""
    cloud = surface_points(2000, np.random.default_rng(seed), extent=0.9)
    pert = PerturbConfig(se3_std=0.2, scale_min=0.5, scale_max=2.0)
    T, s0 = perturb_candidates(torch.eye(4)[None].expand(12, 4, 4), pert, torch.Generator().manual_seed(seed))
    return FitProblem(cloud, T, torch.Generator().manual_seed(seed), s0)


def _throughput_fit(model: LocalSurfaceModel, job: tuple) -> float:
    """Fit the problem of seed ``job[0]`` alone; wall time [s]."""
    seed, cfg = job
    p = _throughput_problem(seed)
    return fit_candidates(model, p.cloud, p.T_C0_C, cfg, p.generator, p.scale0).wall_time_s


def _throughput_fits(model: LocalSurfaceModel, jobs: list[tuple]) -> list[float]:
    """Fit the problems of a chunk of jobs in one optimisation (as stage transfer does)."""
    return [f.wall_time_s for f in fit_many(model, [_throughput_problem(s) for s, _ in jobs], jobs[0][1])]


def object_throughput(objects: int, processes: int, threads: int, params: str = "", batch: int = 0) -> dict:
    """Seconds per object of the fitting of stage transfer: in this process with ``threads``
    torch threads, and on ``processes`` single-threaded workers (wall time / objects), each
    object fitted alone and, as the stage does, ``batch`` objects (0: ``transfer.batch_objects``)
    in one optimisation."""
    import time

    from surfgrasp.transfer.pool import map_batches, map_jobs

    root = _root()
    tc = _params(params).transfer
    cfg, batch = tc.fit, batch or tc.batch_objects
    jobs = [(i, cfg) for i in range(objects)]
    if threads > 0:
        torch.set_num_threads(threads)
    model = _throughput_model(root)
    _throughput_fit(model, (objects, cfg))  # warm-up
    t0 = time.perf_counter()
    serial = [_throughput_fit(model, j) for j in jobs]
    serial_s = (time.perf_counter() - t0) / objects
    t0 = time.perf_counter()
    map_jobs(_throughput_fit, jobs, _throughput_model, root, processes)
    pooled_s = (time.perf_counter() - t0) / objects
    t0 = time.perf_counter()
    map_batches(_throughput_fits, jobs, _throughput_model, root, processes, batch)
    batched_s = (time.perf_counter() - t0) / objects
    print(
        f"{objects} objects x 12 candidates: {serial_s:.2f} s per object in-process "
        f"({torch.get_num_threads()} threads, fit alone {np.mean(serial):.2f} s), "
        f"{pooled_s:.2f} s per object on {processes} workers (worker start-up included), "
        f"{batched_s:.2f} s in batches of {batch} on them ({batched_s / pooled_s:.2f} x)"
    )
    return {
        "objects": objects,
        "candidates": 12,
        "steps": cfg.steps,
        "prune_after": cfg.prune_after,
        "prune_keep": cfg.prune_keep,
        "threads": torch.get_num_threads(),
        "processes": processes,
        "s_per_object_in_process": serial_s,
        "s_per_object_workers": pooled_s,
        "batch_objects": batch,
        "s_per_object_batched_workers": batched_s,
        "batched_over_alone": batched_s / pooled_s,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=0, help="torch.set_num_threads (0: leave)")
    ap.add_argument("--counts", default="4,8,12,24,48")
    ap.add_argument("--steps", type=int, default=FitConfig.steps)
    ap.add_argument("--n-surface", type=int, default=FitConfig.n_surface)
    ap.add_argument("--n-free", type=int, default=FitConfig.n_free)
    ap.add_argument(
        "--prune-after",
        type=int,
        default=FitConfig.prune_after,
        help="successive halving: steps with all candidates (0: no pruning)",
    )
    ap.add_argument("--keep", type=int, default=FitConfig.prune_keep, help="candidates kept after pruning")
    ap.add_argument("--repeats", type=int, default=2, help="best of N")
    ap.add_argument("--ndf-starts", type=int, default=8, help="NDF starts timed beside ours (0: skip NDF)")
    ap.add_argument("--objects", type=int, default=0, help="throughput of stage transfer's fitting (0: off)")
    ap.add_argument("--processes", type=int, default=2, help="workers for --objects")
    ap.add_argument(
        "--batch",
        type=int,
        default=0,
        help="objects per optimisation for --objects (0: transfer.batch_objects)",
    )
    ap.add_argument(
        "--params",
        default="",
        help="params.yaml of --objects' transfer.fit and the NDF sizes (default: the project's)",
    )
    args = ap.parse_args()
    if args.objects > 0:
        print(
            json.dumps(object_throughput(args.objects, args.processes, args.threads, args.params, args.batch))
        )
        return
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    model = LocalSurfaceModel(ModelConfig(), torch.Generator().manual_seed(0)).to(args.device)
    cloud = surface_points(2000, np.random.default_rng(0), extent=0.9)
    cfg = FitConfig(
        steps=args.steps,
        n_surface=args.n_surface,
        n_free=args.n_free,
        prune_after=args.prune_after,
        prune_keep=args.keep,
    )
    pert = PerturbConfig(se3_std=0.2, scale_min=0.5, scale_max=2.0)
    fit_candidates(
        model, cloud, torch.eye(4)[None], FitConfig(steps=3), torch.Generator(), device=args.device
    )
    times = {}
    for k in [int(c) for c in args.counts.split(",")]:
        T, s0 = perturb_candidates(torch.eye(4)[None].expand(k, 4, 4), pert, torch.Generator().manual_seed(k))
        best = min(
            fit_candidates(
                model, cloud, T, cfg, torch.Generator().manual_seed(0), s0, args.device
            ).wall_time_s
            for _ in range(args.repeats)
        )
        times[k] = best
        print(f"{k:3d} candidates: {best:6.2f} s ({best / k * 1e3:6.1f} ms per candidate)")
    out = {
        "device": args.device,
        "steps": cfg.steps,
        "points_per_candidate": cfg.n_surface + cfg.n_free,
        "prune_after": cfg.prune_after,
        "keep": cfg.prune_keep,
        "threads": torch.get_num_threads(),
        "times_s": {str(k): v for k, v in times.items()},
    }
    if 12 in times:
        out["ratio_to_12"] = {str(k): v / times[12] for k, v in times.items()}
    if args.ndf_starts > 0:
        k = args.ndf_starts
        if k not in times:
            T, s0 = perturb_candidates(
                torch.eye(4)[None].expand(k, 4, 4), pert, torch.Generator().manual_seed(k)
            )
            times[k] = min(
                fit_candidates(
                    model, cloud, T, cfg, torch.Generator().manual_seed(0), s0, args.device
                ).wall_time_s
                for _ in range(args.repeats)
            )
        t_ndf = bench_ndf(cloud, k, args.params, args.repeats)
        print(
            f"NDF {k} starts: {t_ndf:6.2f} s; ours {k} candidates: {times[k]:6.2f} s; "
            f"NDF / ours {t_ndf / times[k]:.1f}"
        )
        loss = bench_ndf_loss(k, args.params)
        print(
            f"NDF pose step, {k} starts: {loss['concatenated_ms']:.2f} ms with the concatenated "
            f"descriptors, {loss['layerwise_ms']:.2f} ms layer by layer "
            f"({loss['layerwise_over_concatenated']:.2f}x)"
        )
        out["ndf"] = {
            "starts": k,
            "ndf_s": t_ndf,
            "ours_s": times[k],
            "ndf_over_ours": t_ndf / times[k],
            "pose_step": loss,
        }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
