import numpy as np
import pytest
from mlflow.tracking import MlflowClient

from surfgrasp.tracking.mlflow_run import GROUP_ENV, MlflowRun, default_tracking_uri, flatten
from surfgrasp.tracking.trace import Trace, read_entities


def test_default_uri_is_absolute_sqlite_and_env_wins(tmp_path, monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    assert default_tracking_uri(tmp_path, "") == f"sqlite:///{tmp_path.resolve()}/mlflow.db"
    assert default_tracking_uri(tmp_path, "http://127.0.0.1:5000") == "http://127.0.0.1:5000"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "sqlite:////elsewhere.db")
    assert default_tracking_uri(tmp_path, "http://127.0.0.1:5000") == "sqlite:////elsewhere.db"


def test_flatten_uses_dotted_keys():
    assert flatten({"data": {"sdf": {"seed": 0, "scales": [1, 2]}}, "x": "y"}) == {
        "data.sdf.seed": "0",
        "data.sdf.scales": "[1, 2]",
        "x": "y",
    }


def test_stage_runs_share_a_parent_and_read_back(tmp_path, monkeypatch):
    monkeypatch.setenv(GROUP_ENV, "invocation-1")
    monkeypatch.setenv("DVC_EXP_NAME", "exp-abc")
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    runs = []
    for stage in ("prepare", "sample"):
        run = MlflowRun(uri, "test", stage, tmp_path, tmp_path / "artifacts")
        run.log_params({"data.sdf": {"num_samples": 10, "variance": 0.0025}})
        for step in range(3):
            run.log_metrics({"loss": 1.0 / (step + 1)}, step=step)
        run.end()
        runs.append(run)
    assert runs[0].parent_run_id == runs[1].parent_run_id is not None

    client = MlflowClient(uri)
    stored = client.get_run(runs[1].run_id)
    assert stored.data.params["data.sdf.num_samples"] == "10"
    assert stored.data.tags["surfgrasp.stage"] == "sample"
    assert stored.data.tags["dvc.exp_name"] == "exp-abc"
    assert stored.data.tags["mlflow.parentRunId"] == runs[0].parent_run_id
    assert len(stored.data.tags["surfgrasp.params_hash"]) == 16
    history = client.get_metric_history(runs[1].run_id, "loss")
    assert [m.step for m in history] == [0, 1, 2]
    assert stored.info.status == "FINISHED"


def test_trace_entities_read_back(tmp_path):
    path = tmp_path / "stage.rrd"
    with Trace(path, "surfgrasp/test") as trace:
        trace.pose("world/objects/mug_0", np.eye(4), static=True)
        trace.mesh("world/objects/mug_0/mesh", np.eye(3), np.array([[0, 1, 2]]))
        trace.frame("world/objects/mug_0/grasps/handle", np.eye(4))
        for step in range(4):
            trace.step(step)
            trace.scalar("train/loss", 1.0 / (step + 1))
    entities = read_entities(path)
    assert {"/world/objects/mug_0/mesh", "/world/objects/mug_0/grasps/handle"} <= set(entities)
    assert entities["/train/loss"] == 4


def test_trace_off_still_writes_a_file_and_failure_writes_none(tmp_path, monkeypatch):
    monkeypatch.setenv("RERUN", "off")
    with Trace(tmp_path / "off.rrd", "surfgrasp/test") as trace:
        trace.points("world/objects/x/samples", np.zeros((3, 3)))
    assert "/world/objects/x/samples" not in read_entities(tmp_path / "off.rrd")
    with pytest.raises(RuntimeError), Trace(tmp_path / "failed.rrd", "surfgrasp/test"):
        raise RuntimeError("stage failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["off.rrd"]
