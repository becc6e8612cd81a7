"""Faults: killed stages, concurrent first use of the tracking store, failed sweeps and bad
`dvc exp run` overrides leave nothing behind and no run RUNNING (docs/faults.md).

The slow cases run real stage processes (`stages/prepare.py` on a tiny smoke config), a real
`surfgrasp sweep` and real `dvc exp run` in a throw-away copy of the project.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from surfgrasp import hygiene, io
from surfgrasp.owner import Owner
from surfgrasp.tracking.mlflow_run import (
    GROUP_ENV,
    MlflowRun,
    TrackingUriError,
    default_tracking_uri,
    end_stale_runs,
    ensure_experiment,
    owner_tags,
)

ROOT = Path(__file__).resolve().parents[1]
# A prepare stage of seconds: two procedural mugs and no external mesh.
TINY = [
    "experiment=smoke",
    "data.prepare.external=[]",
    *(
        f"data.prepare.counts.{f}={{train: 0, test: 0}}"
        for f in ("bowl", "bottle", "can", "box", "bag", "headphones", "prim_cylinder", "prim_cuboid")
        + ("cup", "pitcher")
    ),
    "data.prepare.counts.mug={train: 1, test: 1}",
]
# Enough objects that a signal sent once the first is written arrives before the stage ends.
KILLABLE = [*TINY, "data.prepare.counts.mug={train: 6, test: 4}"]


def _dead_owner() -> Owner:
    """The owner token of a process that has exited (and been reaped)."""
    code = "from surfgrasp.owner import Owner; print(Owner.current().token)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    owner = Owner.parse(out.stdout.strip())
    assert owner is not None and owner.alive() is False
    return owner


def _temps(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.rglob(".*.tmp")) if directory.is_dir() else []


# -- fast: the mechanisms -------------------------------------------------------------------
def test_stale_temporaries_of_dead_owners_go_and_others_stay(tmp_path):
    out = tmp_path / "meshes"
    dead, me = _dead_owner(), Owner.current()
    elsewhere = Owner("some-other-host", dead.pid, dead.start)
    names = {
        f".meshes.{dead.token}.abcd_123.tmp": True,  # killed run of this output: removed
        ".meshes.k2j4h5g6.tmp": True,  # old unowned name: removed
        f".meshes.{me.token}.efgh4567.tmp": False,  # a live writer (this process)
        f".meshes.{elsewhere.token}.ijkl8901.tmp": False,  # another host: liveness unknown
        f".sdf.{dead.token}.mnop2345.tmp": False,  # another output's (another stage's)
        "meshes": False,
    }
    for name in names:
        (tmp_path / name).mkdir()
        (tmp_path / name / "part.obj").write_text("v 0 0 0\n")
    removed = io.remove_stale_temporaries(out)
    assert sorted(p.name for p in removed) == sorted(n for n, gone in names.items() if gone)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(n for n, gone in names.items() if not gone)


def test_code_digest_follows_every_python_source(tmp_path):
    """Checkpoint identity: the digest is stable, and changes with any source's contents or
    name; files other than Python sources do not count."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    first = hygiene.code_digest(pkg)
    assert hygiene.code_digest(pkg) == first and len(first) == 64
    (pkg / "notes.md").write_text("not code")
    assert hygiene.code_digest(pkg) == first
    (pkg / "sub" / "b.py").write_text("y = 3\n")
    changed = hygiene.code_digest(pkg)
    assert changed != first
    (pkg / "sub" / "b.py").rename(pkg / "sub" / "c.py")
    assert hygiene.code_digest(pkg) not in (first, changed)
    assert hygiene.code_digest() != first  # the default: the surfgrasp package itself


def test_atomic_writers_name_their_owner(tmp_path):
    with io.atomic_dir(tmp_path / "sdf") as tmp:
        assert tmp.name.startswith(f".sdf.{Owner.current().token}.") and tmp.name.endswith(".tmp")
    with io.atomic_path(tmp_path / "a.json") as tmp:
        assert tmp.name.startswith(f".a.json.{Owner.current().token}.")
        tmp.write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "sdf"]


def test_stage_outputs_come_from_dvc_yaml(tmp_path):
    outs = {str(p.relative_to(ROOT)) for p in hygiene.stage_outputs(ROOT, "train")}
    assert outs == {
        f"{kind}{s}{ext}"
        for s in ("handle", "rim", "cylinder")
        for kind, ext in (
            ("artifacts/models/", ""),
            ("artifacts/traces/train_", ".rrd"),
            ("metrics/train_", ".json"),
        )
    }
    assert ROOT / "artifacts/report/success_vs_nocs_yaw.png" in hygiene.stage_outputs(ROOT, "report")
    assert hygiene.stage_outputs(ROOT, "no_such_stage") == []
    # a foreach stage: DVC's name and the session's name the same expanded outputs
    (tmp_path / "dvc.yaml").write_text(
        "stages:\n  fit:\n    foreach: [a, b]\n    do:\n      cmd: x ${item}\n      outs:\n"
        "        - out/${item}\n      metrics:\n        - m/${item}.json:\n            cache: false\n"
    )
    assert hygiene.stage_outputs(tmp_path, "fit@b") == [tmp_path / "out/b", tmp_path / "m/b.json"]
    assert hygiene.stage_outputs(tmp_path, "fit_b") == hygiene.stage_outputs(tmp_path, "fit@b")


def test_runs_of_dead_owners_end_killed(tmp_path):
    client = MlflowClient(f"sqlite:///{tmp_path}/mlflow.db")
    exp = ensure_experiment(client, "surfgrasp", tmp_path / "artifacts")
    dead = _dead_owner()
    dead_tags = {
        "surfgrasp.host": dead.host,
        "surfgrasp.pid": str(dead.pid),
        "surfgrasp.pid_start": str(dead.start),
    }
    stale = client.create_run(exp, tags=dead_tags).info.run_id
    live = client.create_run(exp, tags=owner_tags()).info.run_id
    other = client.create_run(exp, tags={**dead_tags, "surfgrasp.host": "some-other-host"}).info.run_id
    untagged = client.create_run(exp).info.run_id
    assert end_stale_runs(client, exp) == [stale]
    status = {r: client.get_run(r).info.status for r in (stale, live, other, untagged)}
    assert status == {stale: "KILLED", live: "RUNNING", other: "RUNNING", untagged: "RUNNING"}


# A child of a process called `dvc` reads its invocation key, steps the clock that psutil's
# epoch times derive from (the kernel's boot time in whole seconds moves when NTP or a resumed
# VM steps the wall clock), and reads the key and its own owner again.
_CLOCK_STEP = """
import psutil, psutil._pslinux as linux
from surfgrasp.owner import Owner
from surfgrasp.tracking.mlflow_run import invocation_group
me = Owner.current()
before = invocation_group()
boot = linux.boot_time
linux.boot_time = psutil.boot_time = lambda: boot() + 1.0
print(before, invocation_group(), me.alive(), Owner.parse(me.token).alive())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the tick start time is Linux's")
def test_invocation_key_and_liveness_survive_a_clock_step(tmp_path):
    dvc = tmp_path / "dvc"  # a stand-in `dvc repro`: runs one "stage" as its child
    dvc.write_text(
        f"import subprocess, sys\nsubprocess.run([sys.executable, '-c', {_CLOCK_STEP!r}], check=True)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != GROUP_ENV}
    out = subprocess.run(
        [sys.executable, str(dvc)],
        capture_output=True,
        text=True,
        check=True,
        env={**env, "PYTHONPATH": str(ROOT)},
    )
    before, after, *alive = out.stdout.split()
    assert before.startswith("dvc-") and before == after
    assert alive == ["True", "True"]


def test_sigterm_unwinds_as_an_exception():
    with pytest.raises(hygiene.StageTerminated) as err, hygiene.terminate_as_exception():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises before this ends
    assert err.value.code == 128 + signal.SIGTERM and hygiene.end_status(err.value) == "KILLED"
    assert hygiene.end_status(KeyboardInterrupt()) == "KILLED"
    assert hygiene.end_status(ValueError()) == "FAILED"
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_stage_run_records_its_owner(tmp_path, monkeypatch):
    monkeypatch.setenv(GROUP_ENV, "faults-owner")
    run = MlflowRun(f"sqlite:///{tmp_path}/mlflow.db", "surfgrasp", "prepare", tmp_path, tmp_path / "a")
    run.end("KILLED")
    stored = MlflowClient(f"sqlite:///{tmp_path}/mlflow.db").get_run(run.run_id)
    assert stored.info.status == "KILLED"
    assert {k: stored.data.tags[k] for k in owner_tags()} == owner_tags()


def test_tracking_uri_with_a_password_is_refused(tmp_path, monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    with pytest.raises(TrackingUriError, match="tracking.tracking_uri: .*MLFLOW_TRACKING_USERNAME"):
        default_tracking_uri(tmp_path, "https://alice:secret@mlflow.example.org")
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "postgresql://mlflow:secret@dbhost/mlflow")
    with pytest.raises(TrackingUriError, match="^MLFLOW_TRACKING_URI: "):
        default_tracking_uri(tmp_path, "")
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "https://mlflow.example.org")
    assert default_tracking_uri(tmp_path, "") == "https://mlflow.example.org"


def test_composition_refuses_a_bad_value_and_writes_nothing(tmp_path):
    out = tmp_path / "params.yaml"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "surfgrasp.config.compose", "--output", str(out), "data.sdf.num_samples=lots"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0
    assert "bad value for 'data.sdf.num_samples'" in proc.stderr
    assert list(tmp_path.iterdir()) == []


# -- slow: real processes --------------------------------------------------------------------
def _env(project: Path, **extra: str) -> dict[str, str]:
    dropped = ("MLFLOW_TRACKING_URI", "DVC_ROOT", "RERUN", GROUP_ENV)
    env = {k: v for k, v in os.environ.items() if k not in dropped}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    env["PYTHONPATH"] = str(project)  # the copy's code, as in a sweep job's workspace
    env.update(
        GIT_AUTHOR_NAME="t",
        GIT_AUTHOR_EMAIL="t@example.com",
        GIT_COMMITTER_NAME="t",
        GIT_COMMITTER_EMAIL="t@example.com",
        **extra,
    )
    return env


def _tiny_project(dest: Path, overrides: list[str] = TINY) -> Path:
    from surfgrasp.config.compose import compose_config, to_yaml
    from tests.conftest import copy_project

    project = copy_project(dest)
    (project / "params.yaml").write_text(to_yaml(compose_config(overrides, project / "conf")))
    return project


def _stage_runs(uri: str) -> list:
    client = MlflowClient(uri)
    exp = client.get_experiment_by_name("surfgrasp")
    return client.search_runs([exp.experiment_id], max_results=1000) if exp else []


def _default_sigint() -> None:
    # A background shell starts its children with SIGINT ignored, and Python keeps it so;
    # the stage under test gets Ctrl-C's default, as in a terminal.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start_prepare(project: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "stages/prepare.py"],
        cwd=project,
        env=_env(project),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )


def _wait_for_temp(proc: subprocess.Popen, directory: Path, timeout: float = 300.0) -> None:
    """Until this stage process is inside its atomic write of data/meshes (its own temp
    holds an object)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if proc.poll() is not None:
            raise AssertionError(
                f"stage ended (rc {proc.returncode}) before it could be killed:\n"
                + proc.stderr.read()[-3000:]
            )
        if any(p.is_dir() and any(p.iterdir()) for p in directory.glob(f".meshes.pid{proc.pid}-*.tmp")):
            return
        time.sleep(0.02)
    raise AssertionError("no temporary data/meshes appeared")


@pytest.mark.slow
def test_killed_stage_leaves_nothing_after_the_next_start(tmp_path):
    project = _tiny_project(tmp_path / "project", KILLABLE)
    uri = f"sqlite:///{project}/mlflow.db"
    data = project / "data"

    # SIGKILL: no clean-up code runs; temporaries stay and the run stays RUNNING ...
    proc = _start_prepare(project)
    _wait_for_temp(proc, data)
    proc.kill()
    assert proc.wait() == -signal.SIGKILL
    assert _temps(data) and _temps(project / "artifacts")
    (killed,) = [r for r in _stage_runs(uri) if r.data.tags.get("surfgrasp.role") == "stage"]
    assert killed.info.status == "RUNNING"

    # ... until the next start: SIGTERM and SIGINT then unwind, ending their runs as KILLED.
    for sig, rc in ((signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, -signal.SIGINT)):
        proc = _start_prepare(project)
        _wait_for_temp(proc, data)
        proc.send_signal(sig)
        assert proc.wait(timeout=120) == rc, proc.stderr.read()[-3000:]
        assert _temps(project) == []

    proc = _start_prepare(project)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-3000:]
    assert "left by a killed run" not in err  # the signalled runs cleaned up after themselves
    assert (data / "meshes" / "index.json").is_file()
    assert _temps(project) == []
    stages = sorted(
        (r.info.start_time, r.info.status)
        for r in _stage_runs(uri)
        if r.data.tags.get("surfgrasp.role") == "stage"
    )
    assert [s for _, s in stages] == ["KILLED", "KILLED", "KILLED", "FINISHED"]
    ended = MlflowClient(uri).get_run(killed.info.run_id)
    assert ended.info.status == "KILLED" and "stale-run sweep" in ended.data.tags["surfgrasp.ended_by"]


@pytest.mark.slow
def test_three_stages_started_together_on_a_fresh_store(tmp_path):
    """One invocation (one run group) of three stages at once: the store is created once and
    they share one parent run."""
    store = tmp_path / "store"
    store.mkdir()
    uri = f"sqlite:///{store}/mlflow.db"
    projects = [_tiny_project(tmp_path / f"p{i}") for i in range(3)]
    procs = [
        subprocess.Popen(
            [sys.executable, "stages/prepare.py"],
            cwd=p,
            env=_env(p, MLFLOW_TRACKING_URI=uri, **{GROUP_ENV: "together"}),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        for p in projects
    ]
    errors = [proc.communicate(timeout=600)[1] for proc in procs]
    assert [proc.returncode for proc in procs] == [0, 0, 0], "\n".join(e[-2000:] for e in errors)
    runs = _stage_runs(uri)
    parents = [r for r in runs if r.data.tags.get("surfgrasp.role") == "pipeline"]
    stages = [r for r in runs if r.data.tags.get("surfgrasp.role") == "stage"]
    assert len(parents) == 1 and len(stages) == 3
    assert {r.data.tags["mlflow.parentRunId"] for r in stages} == {parents[0].info.run_id}
    assert all(r.info.status == "FINISHED" for r in runs)


def _sweep(project: Path, *overrides: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "surfgrasp.cli", "sweep", "-m", *TINY, *overrides],
        cwd=project,
        env=_env(project),
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.mark.slow
def test_failed_sweep_leaves_its_parent_failed(tmp_path):
    project = _tiny_project(tmp_path / "project")
    good = _sweep(project, "sweep.name=good", "sweep.targets=[prepare]")
    assert good.returncode == 0, good.stderr[-3000:]
    # Job 0: `dvc repro` fails (no such stage). Job 1: a bad value, refused while composing.
    bad = _sweep(project, "sweep.name=bad", "sweep.targets=[no_such_stage]", "data.sdf.num_samples=8000,lots")
    assert bad.returncode != 0
    runs = _stage_runs(f"sqlite:///{project}/mlflow.db")
    parents = {r.info.run_name: r.info.status for r in runs if r.data.tags.get("surfgrasp.role") == "sweep"}
    assert parents == {"good": "FINISHED", "bad": "FAILED"}
    assert all(r.info.status != "RUNNING" for r in runs)


def _git(project: Path, *args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=project, env=_env(project), capture_output=True, text=True, check=True
    ).stdout


def _digest(path: Path) -> dict[str, str]:
    return {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    """A committed project copy whose prepare stage has run (data/meshes exists)."""
    project = _tiny_project(tmp_path_factory.mktemp("exp") / "project")
    env = _env(project)
    out = subprocess.run(
        [sys.executable, "-m", "dvc", "repro", "prepare"],
        cwd=project,
        env=env,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    _git(project, "add", "-A")
    _git(project, "commit", "-qm", "prepared")
    return project


@pytest.mark.slow
@pytest.mark.parametrize(
    "override, message",
    [
        ("data.sdf.num_samples=lots", "bad value for 'data.sdf.num_samples'"),
        ("+data.sdf.num_sampels=3", "data.sdf.num_sampels"),
        ("data.prepare.counts.mug.train=-3", "data.prepare.counts.mug.train"),
    ],
)
def test_dvc_exp_run_with_a_bad_override_changes_nothing(prepared, override, message):
    project = prepared

    def state() -> dict:
        return {
            "params": (project / "params.yaml").read_bytes(),
            "lock": (project / "dvc.lock").read_bytes(),
            "meshes": _digest(project / "data" / "meshes"),
        }

    before = state()
    out = subprocess.run(
        [sys.executable, "-m", "dvc", "exp", "run", "-S", "experiment=smoke", "-S", override],
        cwd=project,
        env=_env(project),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode != 0
    errors = [line for line in (out.stdout + out.stderr).splitlines() if line.startswith("ERROR")]
    assert len(errors) == 1 and message in errors[0], out.stdout[-2000:] + out.stderr[-2000:]
    assert "Running stage" not in out.stdout + out.stderr
    assert state() == before
    assert _git(project, "status", "--porcelain") == ""
    assert _git(project, "stash", "list") == ""
