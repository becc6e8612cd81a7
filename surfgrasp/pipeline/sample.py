"""Stage `sample`: DeepSDF-style SDF samples for the prepared meshes of ``data.sdf.splits``."""

from __future__ import annotations

import logging
import time
import zlib

import numpy as np
from tqdm import tqdm

from surfgrasp import io
from surfgrasp.artifacts import SdfSamples, Workspace, read_index, save_samples
from surfgrasp.config.schema import SdfConfig
from surfgrasp.objects.io import read_object
from surfgrasp.sdf.sampler import SampleSpec, sample_sdf
from surfgrasp.tracking.trace import TRACE_SPACING_M, Trace, sdf_colors

log = logging.getLogger(__name__)

# Points drawn per traced object: enough to see the shell, light enough to scrub.
TRACE_POINTS = 20_000


def sample_spec(cfg: SdfConfig) -> SampleSpec:
    return SampleSpec(
        num_samples=cfg.num_samples,
        near_fraction=cfg.near_fraction,
        variance=cfg.variance,
        variance_scale=cfg.variance_scale,
        uniform_padding=cfg.uniform_padding,
        num_surface_points=cfg.num_surface_points,
        sign_rays=cfg.sign_rays,
    )


def object_rng(seed: int, name: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(name.encode())])


def _trace_samples(trace: Trace, name: str, row: int, samples: SdfSamples, rng: np.random.Generator) -> None:
    T_W_O = np.eye(4)
    T_W_O[1, 3] = row * TRACE_SPACING_M
    pick = rng.choice(len(samples.points), size=min(TRACE_POINTS, len(samples.points)), replace=False)
    clip = float(np.abs(samples.sdf).max()) or 1.0
    base = f"world/objects/{name}"
    trace.pose(base, T_W_O, static=True)
    trace.points(f"{base}/samples", samples.points[pick], sdf_colors(samples.sdf[pick], clip), static=True)


def sample_all(cfg: SdfConfig, ws: Workspace, trace: Trace, progress: bool = True) -> dict:
    """Write data/sdf/<name>.npz for every object of data/meshes/index.json in ``cfg.splits``."""
    splits = {str(getattr(s, "value", s)) for s in cfg.splits}
    index = [e for e in read_index(ws) if e["split"] in splits]
    spec = sample_spec(cfg)
    total, seconds, inside = 0, 0.0, []
    with io.atomic_dir(ws.sdf_dir) as out:
        for i, entry in enumerate(tqdm(index, desc="sample", unit="obj", disable=not progress)):
            obj = read_object(ws.object_dir(entry["name"]))
            rng = object_rng(cfg.seed, entry["name"])
            start = time.perf_counter()
            samples = sample_sdf(obj.mesh, spec, rng)
            seconds += time.perf_counter() - start
            save_samples(out / ws.sdf_file(entry["name"]).name, samples)
            total += len(samples.sdf)
            inside.append(float((samples.sdf < 0).mean()))
            if i < cfg.trace_objects:
                _trace_samples(trace, entry["name"], i, samples, rng)
    return {
        "objects": len(index),
        "splits": sorted(splits),
        "samples_per_object": cfg.num_samples,
        "samples_per_s": total / seconds if seconds else 0.0,
        "inside_fraction_mean": float(np.mean(inside)) if inside else 0.0,
    }
