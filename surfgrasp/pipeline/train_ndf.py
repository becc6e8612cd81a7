"""Stage `train_ndf`: the NDF occupancy network (docs/ndf.md) -> artifacts/models/ndf/.

Training shapes: the train split of ``ndf.train.families`` (the mugs our handle and rim
models train on, without their cups and pitchers: NDF's paper trains on mugs; labels from
their SDF samples, occupied where sdf < 0) plus
``ndf.train.extra_shapes`` procedural mugs generated and labelled inside this stage.
Validation: ``ndf.train.val_shapes`` further procedural mugs, never trained on; the
occupancy IoU is measured on them, each cloud at random rotations. Occupancy is
sdf < ``ndf.train.occupancy_margin_m`` for training and IoU alike.
"""

from __future__ import annotations

import logging
import time
import zlib

import numpy as np
import torch
from tqdm import tqdm

from surfgrasp import io
from surfgrasp.artifacts import Workspace, load_samples, read_index
from surfgrasp.config.schema import Config
from surfgrasp.ndf.config import CloudSampling, NdfTrainConfig
from surfgrasp.ndf.data import OccupancyShape, ShapeBank, from_samples, generated_shapes, sample_spec
from surfgrasp.ndf.model import NdfNet, save_ndf
from surfgrasp.training.checkpoint import guard_checkpoints, load_latest, restore, save_checkpoint

log = logging.getLogger(__name__)

VAL_QUERY_POINTS = 4000  # labelled points per val shape and rotation in the IoU
TRACE_SHAPES = 2


def training_shapes(cfg: Config, ws: Workspace) -> list[OccupancyShape]:
    t = cfg.ndf.train
    names = [e["name"] for e in read_index(ws) if e["split"] == "train" and e["family"] in t.families]
    if not names:
        raise ValueError(
            f"ndf.train.families {t.families}: data/meshes/index.json has no train objects of them"
        )
    rng = np.random.default_rng([t.seed, zlib.crc32(b"ndf/train")])
    shapes = [from_samples(n, load_samples(ws, n), t.samples_per_shape, rng) for n in names]
    spec = sample_spec(cfg.data.sdf)
    for family in t.families:
        per = t.extra_shapes // len(t.families)
        shapes += generated_shapes(
            family, "extra", per, t.seed, cfg.data.prepare.families, spec, t.samples_per_shape
        )
    return shapes


def val_shapes(cfg: Config) -> list[OccupancyShape]:
    t = cfg.ndf.train
    per = max(1, t.val_shapes // len(t.families))
    return [
        s
        for f in t.families
        for s in generated_shapes(
            f, "val", per, t.seed, cfg.data.prepare.families, sample_spec(cfg.data.sdf), t.samples_per_shape
        )
    ]


def occupancy_scores(net: NdfNet, bank: ShapeBank, t: NdfTrainConfig, units_per_m: float) -> dict[str, float]:
    """IoU and accuracy of predicted occupancy (logit > 0) over every val shape and rotation.

    The rotations and point draws come from a fixed generator, so successive evaluations
    score the same queries."""
    gen = torch.Generator().manual_seed(t.seed + 1)
    inter = union = correct = total = 0.0
    net.eval()
    with torch.no_grad():
        for _ in range(t.val_rotations):
            for i in range(len(bank)):
                cloud, q, y = bank.batch([i], t.cloud_points, VAL_QUERY_POINTS, units_per_m, gen)
                pred = net(cloud, q) > 0
                gt = y > 0.5
                inter += float((pred & gt).sum())
                union += float((pred | gt).sum())
                correct += float((pred == gt).sum())
                total += gt.numel()
    net.train()
    return {"val_iou": inter / max(union, 1.0), "val_accuracy": correct / max(total, 1.0)}


def trace_snapshot(
    trace, net: NdfNet, bank: ShapeBank, t: NdfTrainConfig, units_per_m: float, step: int
) -> None:
    """Val clouds (turned by a random rotation) with the points predicted occupied."""
    gen = torch.Generator().manual_seed(t.seed + 2)
    trace.step(step)
    with torch.no_grad():
        for i in range(min(TRACE_SHAPES, len(bank))):
            cloud, q, _ = bank.batch([i], t.cloud_points, VAL_QUERY_POINTS, units_per_m, gen)
            occ = net(cloud, q)[0] > 0
            base = f"world/val/{bank.names[i]}"
            offset = np.eye(4)
            offset[0, 3] = 0.3 * i
            trace.pose(base, offset, static=True)
            trace.points(f"{base}/cloud", cloud[0].numpy() / units_per_m, radius=0.001)
            trace.points(
                f"{base}/predicted_occupied",
                q[0][occ].numpy() / units_per_m,
                np.tile(np.array([[230, 90, 40]], np.uint8), (int(occ.sum()), 1)),
                radius=0.0015,
            )


def train_ndf(cfg: Config, ws: Workspace, run, trace, progress: bool = True) -> dict:
    """Train (resuming from artifacts/checkpoints/ndf) and write artifacts/models/ndf."""
    t, mc = cfg.ndf.train, cfg.ndf.model
    if t.torch_threads:
        torch.set_num_threads(t.torch_threads)
    t0 = time.perf_counter()
    fps_points = t.cloud_points if mc.cloud_sampling == CloudSampling.fps else 0
    train = ShapeBank(training_shapes(cfg, ws), t.occupancy_margin_m, fps_points, t.fps_pool, t.seed)
    val = ShapeBank(val_shapes(cfg), t.occupancy_margin_m, fps_points, t.fps_pool, t.seed + 1)
    data_s = time.perf_counter() - t0
    log.info(
        "train_ndf: %d training shapes (%d extra procedural), %d val shapes, data %.1f s",
        len(train),
        t.extra_shapes,
        len(val),
        data_s,
    )
    torch.manual_seed(t.seed)
    net = NdfNet(mc).to(cfg.device)
    opt = torch.optim.Adam(net.parameters(), lr=t.lr)
    gen = torch.Generator().manual_seed(t.seed)
    ckpt_dir = ws.ndf_checkpoint_dir
    guard_checkpoints(ckpt_dir, [mc, t, train.names, float(sum(p.sum() for p in train.points))])
    start, history = 0, []
    # The last step's loss and accuracy and the time spent so far, carried by the checkpoints
    # so that a resumed run (even one with no steps left) reports the whole training's.
    loss = acc = float("nan")
    prior_s = prior_cpu_s = 0.0
    ck = load_latest(ckpt_dir)
    if ck is not None:
        restore(ck, {"net": net}, {"opt": opt}, {"gen": gen})
        scalars = ck.meta["scalars"]
        start, history = ck.step, list(scalars.get("history", []))
        loss, acc = float(scalars.get("final_bce", loss)), float(scalars.get("final_train_accuracy", acc))
        prior_s = float(scalars.get("train_wall_s", float("nan")))
        prior_cpu_s = float(scalars.get("train_cpu_s", float("nan")))
        log.info("train_ndf: resumed at step %d", start)
    # Balanced BCE: occupied points are the minority (about a quarter of the samples), and
    # an unweighted loss first settles on "all empty".
    p_occ = min(max(train.occupied_fraction(), 1e-3), 1 - 1e-3)
    loss_fn = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor((1 - p_occ) / p_occ, device=cfg.device))
    t_train, cpu_train = time.perf_counter(), time.process_time()

    def spent() -> tuple[float, float]:
        return prior_s + time.perf_counter() - t_train, prior_cpu_s + time.process_time() - cpu_train

    for step in tqdm(
        range(start, t.steps), desc="train_ndf", disable=not progress, initial=start, total=t.steps
    ):
        idx = torch.randint(len(train), (t.batch_shapes,), generator=gen).tolist()
        cloud, q, y = train.batch(idx, t.cloud_points, t.query_points, mc.units_per_m, gen, t.scale_jitter)
        cloud, q, y = cloud.to(cfg.device), q.to(cfg.device), y.to(cfg.device)
        logits = net(cloud, q)
        batch_loss = loss_fn(logits, y)
        opt.zero_grad(set_to_none=True)
        batch_loss.backward()
        opt.step()
        done = step + 1
        loss, acc = batch_loss.item(), ((logits > 0) == (y > 0.5)).float().mean().item()
        if done % t.log_every == 0:
            run.log_metrics({"train/bce": loss, "train/accuracy": acc}, step=done)
        if done % t.val_every == 0 or done == t.steps:
            scores = occupancy_scores(net, val, t, mc.units_per_m)
            history.append({"step": done, **scores})
            run.log_metrics({f"val/{k}": v for k, v in scores.items()}, step=done)
            trace.scalar("metrics/val_iou", scores["val_iou"])
            trace_snapshot(trace, net, val, t, mc.units_per_m, done)
        if done % t.checkpoint_every == 0 or done == t.steps:
            wall_s, cpu_s = spent()
            scalars = {"history": history, "final_bce": loss, "final_train_accuracy": acc}
            scalars |= {"train_wall_s": wall_s, "train_cpu_s": cpu_s}
            save_checkpoint(ckpt_dir, done, {"net": net}, {"opt": opt}, {"gen": gen}, scalars=scalars)
    train_s, train_cpu_s = spent()
    net.cpu().eval()
    scores = occupancy_scores(net, val, t, mc.units_per_m)
    info = {"training_shapes": train.names, "val_shapes": val.names, "steps": t.steps, **scores}
    with io.atomic_dir(ws.ndf_model_dir) as out:
        save_ndf(out, net, info)
    return {
        **scores,
        "final_bce": loss,
        "final_train_accuracy": acc,
        "training_shapes": len(train),
        "extra_shapes": t.extra_shapes,
        "val_shapes": len(val),
        "steps": t.steps,
        "resumed_at": start,
        "data_s": data_s,
        "train_wall_s": train_s,  # the whole training's, resumed runs summed
        "train_cpu_s": train_cpu_s,  # process CPU time: on a shared machine, wall time is not the cost
        "val_history": history,
    }
