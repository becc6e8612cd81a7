"""The cluster set-up of docs/cluster.md, on this machine: an MLflow server, a DVC remote."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from surfgrasp.cli.app import main as cli_main
from surfgrasp.tracking.mlflow_run import MlflowRun

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def mlflow_server(tmp_path):
    port = _free_port()
    cmd = [
        sys.executable,
        "-m",
        "mlflow",
        "server",
        "--host",
        "127.0.0.1",
        "--port",
        str(port),
        "--workers",
        "1",
        "--backend-store-uri",
        f"sqlite:///{tmp_path}/server.db",
        "--artifacts-destination",
        str(tmp_path / "server-artifacts"),
    ]
    log = open(tmp_path / "server.log", "w")  # noqa: SIM115 - the server outlives this block
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 120
        while True:
            try:
                with urllib.request.urlopen(f"{url}/health", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:  # not listening yet; the deadline below ends the wait
                pass
            if proc.poll() is not None or time.time() > deadline:
                raise RuntimeError(
                    "mlflow server did not start:\n" + (tmp_path / "server.log").read_text()[-3000:]
                )
            time.sleep(0.5)
        yield url, tmp_path
    finally:
        os.killpg(proc.pid, 15)
        proc.wait(timeout=30)
        log.close()


def test_mlflow_server_receives_a_stage_run(mlflow_server, tmp_path, capsys):
    url, server_dir = mlflow_server
    run = MlflowRun(url, "surfgrasp", "transfer", tmp_path, tmp_path / "local-artifacts")
    run.log_params({"transfer": {"fit": {"steps": 7}}})
    run.log_metrics({"grasps": 12.0})
    (tmp_path / "metrics.json").write_text('{"grasps": 12}')
    run.log_artifact(tmp_path / "metrics.json", "metrics")
    run.end()

    client = MlflowClient(url)
    stored = client.get_run(run.run_id)
    assert stored.info.status == "FINISHED" and stored.data.params["transfer.fit.steps"] == "7"
    assert stored.data.metrics["grasps"] == 12.0
    assert [a.path for a in client.list_artifacts(run.run_id, "metrics")] == ["metrics/metrics.json"]
    assert list((server_dir / "server-artifacts").rglob("metrics.json"))  # proxied to the server's store
    assert not (tmp_path / "local-artifacts").exists()
    assert cli_main(["compare", "--tracking-uri", url, "--all-metrics", run.run_id]) == 0
    assert "transfer.fit.steps" in capsys.readouterr().out


def _dvc(cwd: Path, *args: str) -> str:
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    env.pop("DVC_ROOT", None)
    out = subprocess.run(
        [sys.executable, "-m", "dvc", *args], cwd=cwd, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, " ".join(args) + "\n" + out.stdout + out.stderr
    return out.stdout + out.stderr


def _stage_project(path: Path, remote: Path) -> Path:
    path.mkdir()
    _dvc(path, "init", "--no-scm", "-q")
    _dvc(path, "remote", "add", "-d", "storage", str(remote))
    (path / "in.txt").write_text("3\n")
    (path / "dvc.yaml").write_text(
        "stages:\n  square:\n    cmd: python -c \"n=int(open('in.txt').read()); "
        "open('out.txt','w').write(str(n*n))\"\n"
        "    deps: [in.txt]\n    outs: [out.txt]\n"
    )
    return path


def test_local_dvc_remote_round_trips_an_artifact_and_the_run_cache(tmp_path):
    remote = tmp_path / "remote"
    first = _stage_project(tmp_path / "first", remote)
    assert "Running stage 'square'" in _dvc(first, "repro")
    _dvc(first, "push", "--run-cache")

    # The same project elsewhere, with an empty cache: outputs come back from the remote ...
    second = tmp_path / "second"
    shutil.copytree(first, second, ignore=shutil.ignore_patterns("cache", "tmp", "out.txt"))
    _dvc(second, "pull")
    assert (second / "out.txt").read_text() == "9"

    # ... and without a dvc.lock the run cache spares the stage.
    third = tmp_path / "third"
    shutil.copytree(first, third, ignore=shutil.ignore_patterns("cache", "tmp", "out.txt", "dvc.lock"))
    log = _dvc(third, "repro", "--pull")  # fetch run-cache entries and their outputs as needed
    assert "Stage 'square' is cached - skipping run" in log and "Running stage" not in log
    assert (third / "out.txt").read_text() == "9"
