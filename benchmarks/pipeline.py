"""Wall and CPU seconds of every pipeline stage, run from an empty cache, with the work done.

Clones a revision of this repository (``--rev``, default HEAD) into a scratch folder, composes
its params.yaml for ``--experiment`` (demo: the default run; smoke: seconds per stage), and
runs ``dvc repro --single-item <stage>`` for each stage in the pipeline's order, alone. Each
stage's wall seconds and CPU seconds (user + system of the stage and every worker process it
waited for: ``resource.getrusage(RUSAGE_CHILDREN)`` before and after) are measured here; the
work it did (objects, fits, trials, training steps) is read from its metrics file, so the CPU
seconds per unit of work compare between commits whatever the sizes. ``--baseline-rev`` runs
an older revision the same way in the same call and prints the ratios.

Prints a table, then one JSON line. Target: the default (demo) run from empty in 15 minutes
on 2 cores (``target_ratio``: total wall seconds over 900).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 900.0
STAGES = (
    "prepare",
    "sample",
    "train",
    "train_ndf",
    "train_ablation",
    "align",
    "scan",
    "tune",
    "auto",
    "transfer",
    "precision",
    "evaluate",
    "report",
)


def _count(path: Path, key: str) -> int:
    return len(json.loads(path.read_text())[key]) if path.is_file() else 0


def work_done(project: Path, stage: str) -> tuple[float, str]:
    """(units, unit name) of the work a stage did, from its outputs."""
    m = project / "metrics"

    def metric(name: str) -> dict:
        f = m / f"{name}.json"
        return json.loads(f.read_text()) if f.is_file() else {}

    if stage == "prepare":
        return metric("prepare").get("objects", 0), "objects"
    if stage == "sample":
        return metric("sample").get("objects", 0), "objects"
    if stage in ("train", "train_ablation"):
        prefix = "train_ablation_" if stage == "train_ablation" else "train_"
        files = [
            f for f in m.glob(f"{prefix}*.json") if stage == "train_ablation" or "ablation" not in f.name
        ]
        files = [f for f in files if f.stem != "train_ndf"]
        return sum(json.loads(f.read_text()).get("steps", 0) for f in files), "training steps"
    if stage == "train_ndf":
        return metric("train_ndf").get("steps", 0), "training steps"
    if stage == "align":
        cats = [v for v in metric("align").values() if isinstance(v, dict)]
        return sum(int(c.get("repeats", 1)) for c in cats), "trainings"
    if stage == "scan":
        s = metric("scan")
        return s.get("scans", 0) + s.get("ideal_sensing_scans", 0), "scans"
    if stage == "tune":
        return _count(project / "artifacts/tune/trials.json", "trials"), "val trials"
    if stage == "auto":
        return _count(project / "artifacts/auto/fits.json", "objects"), "objects fitted by every surface"
    if stage == "transfer":
        return metric("transfer").get("grasps", 0), "grasps"
    if stage == "precision":
        return metric("precision").get("objects", 0), "mugs"
    if stage == "evaluate":
        return _count(project / "artifacts/evaluate/trials.json", "trials"), "trial records"
    return 1, "run"


def run_stages(rev: str, experiment: str, workdir: Path, stages: list[str]) -> list[dict]:
    """Clone ``rev`` into ``workdir``, compose ``experiment``, run each stage alone."""
    project = workdir / f"project_{rev.replace('/', '_')}"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(project)], check=True)
    subprocess.run(["git", "-C", str(project), "checkout", "-q", rev], check=True)
    env = {
        **os.environ,
        "PYTHONPATH": str(project),  # the clone's package, not the editable install's
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
        "MLFLOW_TRACKING_URI": f"sqlite:///{project}/mlflow.db",
    }
    subprocess.run(
        [sys.executable, "-m", "surfgrasp.config.compose", f"experiment={experiment}"],
        cwd=project,
        env=env,
        check=True,
        capture_output=True,
    )
    rows = []
    for stage in stages:
        before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        out = subprocess.run(
            [sys.executable, "-m", "dvc", "repro", "--single-item", stage],
            cwd=project,
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if out.returncode != 0:
            raise SystemExit(f"benchmarks/pipeline.py: stage {stage} at {rev} failed:\n{out.stderr[-2000:]}")
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        units, unit = work_done(project, stage)
        rows.append(
            {
                "stage": stage,
                "wall_s": wall,
                "cpu_s": cpu,
                "work": units,
                "unit": unit,
                "cpu_s_per_unit": cpu / units if units else None,
            }
        )
        print(f"  {rev} {stage}: {wall:.1f} s wall, {cpu:.1f} s CPU, {units} {unit}", flush=True)
    return rows


def table(rows: list[dict], base: list[dict] | None) -> str:
    by_stage = {r["stage"]: r for r in base or []}
    head = "| stage | wall s | CPU s | work | CPU s per unit |" + (" wall / baseline |" if base else "")
    lines = [head, "|" + " --- |" * (head.count("|") - 1)]
    for r in rows:
        per = f"{r['cpu_s_per_unit']:.3g}" if r["cpu_s_per_unit"] else "-"
        line = f"| {r['stage']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['work']:g} {r['unit']} | {per} |"
        if base:
            b = by_stage.get(r["stage"])
            line += f" {r['wall_s'] / b['wall_s']:.2f} |" if b and b["wall_s"] else " - |"
        lines.append(line)
    total = sum(r["wall_s"] for r in rows)
    lines.append(
        f"| total | {total:.1f} | {sum(r['cpu_s'] for r in rows):.1f} | | |" + (" |" if base else "")
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", default="HEAD", help="the revision to time (default HEAD)")
    ap.add_argument("--baseline-rev", default="", help="an older revision to time the same way ('' none)")
    ap.add_argument("--experiment", default="demo", help="demo (the default run) or smoke")
    ap.add_argument("--stages", default=",".join(STAGES), help="comma-separated, in pipeline order")
    ap.add_argument("--keep", action="store_true", help="keep the scratch clones")
    args = ap.parse_args(argv)
    stages = [s for s in args.stages.split(",") if s]
    unknown = sorted(set(stages) - set(STAGES))
    if unknown:
        ap.error(f"--stages: unknown {unknown}; known: {', '.join(STAGES)}")
    workdir = Path(tempfile.mkdtemp(prefix="surfgrasp_pipeline_bench_"))
    try:
        rows = run_stages(args.rev, args.experiment, workdir, stages)
        base = run_stages(args.baseline_rev, args.experiment, workdir, stages) if args.baseline_rev else None
    finally:
        if not args.keep:
            shutil.rmtree(workdir, ignore_errors=True)
    print(table(rows, base))
    total = sum(r["wall_s"] for r in rows)
    out = {
        "rev": args.rev,
        "experiment": args.experiment,
        "cores": len(os.sched_getaffinity(0)),
        "stages": rows,
        "total_wall_s": total,
        "total_cpu_s": sum(r["cpu_s"] for r in rows),
        "target_s": TARGET_S,
        "target_ratio": total / TARGET_S,
        "meets_target": total <= TARGET_S,
    }
    if base:
        out["baseline_rev"] = args.baseline_rev
        out["baseline_total_wall_s"] = sum(r["wall_s"] for r in base)
        out["total_ratio"] = total / out["baseline_total_wall_s"]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
