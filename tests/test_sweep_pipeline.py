"""End to end: `surfgrasp sweep` (Hydra multirun) and `dvc exp run --queue` on the smoke config.

One project copy is shared by the module: a 2x2 sweep, the same sweep again, a parallel
(joblib) sweep, a submitit-local sweep and a DVC queue, all on one DVC cache and one MLflow
database - the way a researcher would use them one after another.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from surfgrasp import io

pytestmark = pytest.mark.slow

SMOKE_2X2 = ["experiment=smoke", "transfer.fit.steps=5,10", "transfer.candidates.count=2,4"]


def _env(project: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("MLFLOW_TRACKING_URI", "DVC_ROOT", "RERUN")}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    env.update(
        GIT_AUTHOR_NAME="t",
        GIT_AUTHOR_EMAIL="t@example.com",
        GIT_COMMITTER_NAME="t",
        GIT_COMMITTER_EMAIL="t@example.com",
    )
    return env


def sweep(project: Path, *overrides: str) -> str:
    out = subprocess.run(
        [sys.executable, "-m", "surfgrasp.cli", "sweep", "-m", *overrides],
        cwd=project,
        env=_env(project),
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-5000:]
    return out.stdout + out.stderr


def runs(project: Path, role: str, **tags: str) -> list:
    client = MlflowClient(f"sqlite:///{project}/mlflow.db")
    exp = client.get_experiment_by_name("surfgrasp")
    filt = " and ".join(
        [f"tags.`surfgrasp.role` = '{role}'", *(f"tags.`{k}` = '{v}'" for k, v in tags.items())]
    )
    return client.search_runs([exp.experiment_id], filter_string=filt, max_results=10_000)


def sweep_jobs(project: Path, name: str) -> tuple[object, list]:
    (parent,) = [r for r in runs(project, "sweep") if r.info.run_name == name]
    jobs = [r for r in runs(project, "job") if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    return parent, sorted(jobs, key=lambda r: int(r.data.tags["surfgrasp.job"]))


def job_files(project: Path, parent) -> list[dict]:
    sweep_dir = project / "artifacts" / "sweeps" / parent.data.tags["surfgrasp.sweep"]
    return [
        io.read_json(p)
        for p in sorted(sweep_dir.glob("job_*/job.json"), key=lambda p: int(p.parent.name[4:]))
    ]


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    from tests.conftest import copy_project

    project = copy_project(tmp_path_factory.mktemp("sweep"))
    log = sweep(project, *SMOKE_2X2, "sweep.name=first")
    return project, log


def test_2x2_sweep_gives_four_jobs_under_one_parent(project):
    project, log = project
    parent, jobs = sweep_jobs(project, "first")
    assert parent.info.status == "FINISHED" and len(jobs) == 4
    combos = {(j.data.params["transfer.fit.steps"], j.data.params["transfer.candidates.count"]) for j in jobs}
    assert combos == {("5", "2"), ("5", "4"), ("10", "2"), ("10", "4")}
    assert all(j.data.params["experiment"] == "smoke" and j.info.status == "FINISHED" for j in jobs)
    for job in jobs:  # every stage's metrics on the job's run, whether it ran or came from the cache
        metrics = job.data.metrics
        assert "evaluate.mugs-handle.ours.success_rate" in metrics and "train_handle.wall_s" in metrics
        assert "precision.objects" in metrics and "report.wall_s" in metrics
    # Stage runs nest under the job that ran them; the models are trained once for the sweep.
    stage_runs = runs(project, "stage")
    job_ids = {j.info.run_id for j in jobs}
    assert {r.data.tags["mlflow.parentRunId"] for r in stage_runs} <= job_ids
    names = [r.data.tags["surfgrasp.stage"] for r in stage_runs]
    assert names.count("train_handle") == names.count("train_rim") == names.count("prepare") == 1
    assert names.count("transfer") == 4 and names.count("evaluate") == 4
    files = job_files(project, parent)
    assert "train" in files[0]["stages_run"]
    assert all("train" not in f["stages_run"] for f in files[1:])
    assert all("train" in f["stages_cached"] for f in files[1:])
    assert "Stage 'train' is cached" in log  # visible in the sweep's log


def test_identical_sweep_recomputes_nothing(project):
    project, _ = project
    before = len(runs(project, "stage"))
    sweep(project, *SMOKE_2X2, "sweep.name=again")
    parent, jobs = sweep_jobs(project, "again")
    assert len(jobs) == 4 and len(runs(project, "stage")) == before
    first_parent, first = sweep_jobs(project, "first")
    every_stage = set(job_files(project, first_parent)[0]["stages_run"])  # the first job ran them all
    again = job_files(project, parent)
    assert all(f["stages_run"] == [] and set(f["stages_cached"]) == every_stage for f in again)
    key = "evaluate.mugs-rim.ours.success_rate"
    assert [j.data.metrics[key] for j in jobs] == [j.data.metrics[key] for j in first]
    assert jobs[0].data.metrics["sweep.stages_run"] == 0


def test_parallel_jobs_write_both_runs(project):
    """Two joblib workers run the transfer stage at the same time on one sqlite store and cache."""
    project, _ = project
    sweep(
        project,
        "experiment=smoke",
        "transfer.fit.steps=3",
        "transfer.candidates.count=2,4",
        "sweep.targets=[transfer]",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        "sweep.name=parallel",
    )
    parent, jobs = sweep_jobs(project, "parallel")
    assert parent.info.status == "FINISHED"
    assert sorted(j.data.params["transfer.candidates.count"] for j in jobs) == ["2", "4"]
    assert all(j.info.status == "FINISHED" and "transfer.grasps" in j.data.metrics for j in jobs)
    transfer_runs = [
        r
        for r in runs(project, "stage", **{"surfgrasp.stage": "transfer"})
        if r.data.tags["mlflow.parentRunId"] in {j.info.run_id for j in jobs}
    ]
    assert len(transfer_runs) == 2 and all(r.info.status == "FINISHED" for r in transfer_runs)


def test_submitit_local_executor_runs_jobs(project):
    """The cluster launcher (docs/cluster.md) with submitit's local executor instead of SLURM."""
    project, _ = project
    sweep(
        project,
        "experiment=smoke",
        "transfer.fit.steps=5,10",
        "transfer.candidates.count=2",
        "sweep.targets=[scan]",
        "hydra/launcher=submitit_local",
        "hydra.launcher.timeout_min=20",
        "sweep.name=submitit",
    )
    parent, jobs = sweep_jobs(project, "submitit")
    assert len(jobs) == 2 and all(j.info.status == "FINISHED" for j in jobs)
    assert (project / "artifacts" / "sweeps" / parent.data.tags["surfgrasp.sweep"] / ".submitit").is_dir()


def test_dvc_queue_writes_to_the_same_store(project):
    project, _ = project
    env = _env(project)

    def dvc(*args: str) -> str:
        out = subprocess.run(
            [sys.executable, "-m", "dvc", *args], cwd=project, env=env, capture_output=True, text=True
        )
        assert out.returncode == 0, " ".join(args) + "\n" + out.stdout[-3000:] + out.stderr[-3000:]
        return out.stdout

    subprocess.run(["git", "add", "-A"], cwd=project, env=env, check=True)
    subprocess.run(["git", "commit", "-qm", "base"], cwd=project, env=env, check=True)
    dvc(
        "exp",
        "run",
        "--queue",
        "-S",
        "experiment=smoke",
        "-S",
        "transfer.candidates.count=2",
        "-S",
        "transfer.fit.steps=6,10",
    )
    dvc("queue", "start", "-j", "1")
    deadline = time.time() + 900
    while time.time() < deadline:
        status = dvc("queue", "status")
        if "Queued" not in status and "Running" not in status:
            break
        time.sleep(5)
    assert "Success" in status and "Failed" not in status, status
    names = [line.split()[1] for line in status.splitlines() if "Success" in line]  # Task Name Created Status
    assert len(names) == 2
    stage_runs = runs(project, "stage", **{"surfgrasp.stage": "transfer"})
    steps = {
        r.data.tags["dvc.exp_name"]: r.data.params["transfer.fit.steps"]
        for r in stage_runs
        if r.data.tags.get("dvc.exp_name") in names
    }
    # The new combination ran its stages, logged to the project's database under its name;
    # the other one normally comes from the sweeps' run cache (unless the code changed since).
    assert "6" in steps.values() and set(steps.values()) <= {"6", "10"}
