"""Sweep building blocks without running the pipeline: config split, job workspace, compare."""

from __future__ import annotations

import csv
import io as _io
from pathlib import Path

import pytest
from configobj import ConfigObj
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from surfgrasp.cli.app import main as cli_main
from surfgrasp.config.compose import ConfigError, compose_config, to_yaml
from surfgrasp.sweep.compare import CompareError, compare, differing_params
from surfgrasp.sweep.job import collect_metrics, override_params, split_config, stage_events
from surfgrasp.sweep.workspace import dvc_cache_dir, make_job_project
from surfgrasp.tracking.mlflow_run import PARENT_ENV, MlflowRun

ROOT = Path(__file__).resolve().parents[1]


def compose_sweep(overrides: list[str]):
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
            return compose(config_name="sweep", overrides=overrides)
    finally:
        GlobalHydra.instance().clear()


@pytest.mark.parametrize("overrides", [[], ["experiment=smoke", "transfer.fit.steps=7"]])
def test_job_params_equal_params_yaml_composition(overrides):
    """A job's params.yaml is exactly what `surfgrasp-config` / DVC compose for its overrides,
    so sweep jobs and `dvc repro` share run-cache entries."""
    cfg, text, settings = split_config(compose_sweep(overrides), "test")
    assert text == to_yaml(compose_config(overrides, ROOT / "conf"))
    assert "sweep" not in OmegaConf.create(text)
    assert settings.targets == [] and settings.keep_workspace is True
    assert cfg.transfer.fit.steps == (
        7 if overrides else compose_config([], ROOT / "conf").transfer.fit.steps
    )


def test_bad_sweep_settings_name_the_key():
    with pytest.raises(ConfigError, match="sweep.targetz"):
        split_config(compose_sweep(["+sweep.targetz=[x]"]), "job 0")
    with pytest.raises(ConfigError, match=r"sweep.cache_type \['rsync'\]"):
        split_config(compose_sweep(["sweep.cache_type=[rsync]"]), "job 0")
    with pytest.raises(ConfigError, match="transfer.fit.stepz"):
        split_config(compose_sweep(["+transfer.fit.stepz=3"]), "job 0")


def test_override_params_and_stage_events():
    assert override_params(["a.b=1", "+c=x=y", "~d", "++e=[1,2]"]) == {
        "a.b": "1",
        "c": "x=y",
        "d": "<deleted>",
        "e": "[1,2]",
    }
    lines = [
        "Running stage 'prepare':",
        "> python stages/prepare.py",
        "Stage 'train' is cached - skipping run, checking out outputs",
        "Stage 'scan' didn't change, skipping",
        "Running stage 'transfer':",
    ]
    assert stage_events(lines) == (["prepare", "transfer"], ["train", "scan"])


def test_job_project_shares_the_cache(tmp_path):
    cache = tmp_path / "cache"
    project = make_job_project(ROOT, tmp_path / "job", "seed: 3\n", cache, ["hardlink", "copy"])
    conf = ConfigObj(str(project / ".dvc" / "config"))
    assert conf["core"]["no_scm"] == "true"
    assert conf["cache"]["dir"] == str(cache) and conf["cache"]["type"] == "hardlink,copy"
    assert (project / "params.yaml").read_text() == "seed: 3\n"
    assert (project / "surfgrasp" / "sweep" / "job.py").is_file() and (project / "dvc.yaml").is_file()
    assert not list(project.rglob("__pycache__"))
    with pytest.raises(FileExistsError, match="already there"):
        make_job_project(ROOT, tmp_path / "job", "", cache, ["copy"])


def test_cache_dir_resolution(tmp_path):
    (tmp_path / ".dvc").mkdir()
    assert dvc_cache_dir(tmp_path, "") == (tmp_path / ".dvc" / "cache").resolve()
    assert dvc_cache_dir(tmp_path, "shared/cache") == (tmp_path / "shared" / "cache").resolve()
    (tmp_path / ".dvc" / "config.local").write_text("[cache]\n    dir = ../elsewhere\n")
    assert dvc_cache_dir(tmp_path, "") == (tmp_path / "elsewhere").resolve()


def test_collect_metrics_prefixes_the_stage(tmp_path):
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics" / "evaluate.json").write_text(
        '{"mugs-rim": {"ours": {"success_rate": 0.5, "n": 4}}}'
    )
    (tmp_path / "metrics" / "transfer.json").write_text('{"wall_s": 2.0, "note": "text is skipped"}')
    assert collect_metrics(tmp_path) == {
        "evaluate.mugs-rim.ours.success_rate": 0.5,
        "evaluate.mugs-rim.ours.n": 4.0,
        "transfer.wall_s": 2.0,
    }


def test_stage_run_nests_under_an_explicit_parent_it_does_not_end(tmp_path, monkeypatch):
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = MlflowClient(uri)
    exp = client.create_experiment("t", artifact_location=(tmp_path / "art").as_uri())
    job = client.create_run(exp, run_name="job 0").info.run_id
    monkeypatch.setenv(PARENT_ENV, job)
    run = MlflowRun(uri, "t", "transfer", tmp_path, tmp_path / "art")
    run.end()
    assert client.get_run(run.run_id).data.tags["mlflow.parentRunId"] == job
    assert client.get_run(job).info.status == "RUNNING"


def _fake_sweep(client: MlflowClient, exp: str, sweep_id: str, values: list[tuple[str, str, float]]) -> str:
    parent = client.create_run(
        exp, run_name=f"sweep {sweep_id}", tags={"surfgrasp.role": "sweep", "surfgrasp.sweep": sweep_id}
    ).info.run_id
    for num, (steps, count, success) in enumerate(values):
        run = client.create_run(
            exp,
            run_name=f"job {num}: transfer.fit.steps={steps}",
            tags={"surfgrasp.role": "job", "mlflow.parentRunId": parent},
        ).info.run_id
        client.log_param(run, "transfer.fit.steps", steps)
        client.log_param(run, "transfer.candidates.count", count)
        client.log_param(run, "experiment", "smoke")
        client.log_metric(run, "evaluate.mugs-rim.ours.success_rate", success)
        client.log_metric(run, "evaluate.mugs-rim.naive.success_rate", 0.25)
        client.set_terminated(run)
    client.set_terminated(parent)
    return parent


def test_compare_a_sweep(tmp_path):
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = MlflowClient(uri)
    exp = client.create_experiment("surfgrasp", artifact_location=(tmp_path / "art").as_uri())
    _fake_sweep(client, exp, "old", [("1", "2", 0.0)])
    parent = _fake_sweep(
        client, exp, "s1", [("5", "2", 0.5), ("10", "2", 0.75), ("5", "4", 1.0), ("10", "4", 1.0)]
    )

    result = compare(client, "surfgrasp", sweep="s1")
    assert [r.name.split(":")[0] for r in result.rows] == ["job 0", "job 1", "job 2", "job 3"]
    assert result.params == ["transfer.candidates.count", "transfer.fit.steps"]  # experiment is equal
    assert result.metrics == ["evaluate.mugs-rim.ours.success_rate"]
    assert compare(client, "surfgrasp", sweep=parent).rows[0].run_id == result.rows[0].run_id
    assert len(compare(client, "surfgrasp").rows) == 4  # latest sweep

    table = result.markdown().splitlines()
    assert table[0].startswith("|") and "job 3" in table[0]
    assert any(line.startswith("| transfer.fit.steps") and "| 10 " in line for line in table)
    rows = list(csv.DictReader(_io.StringIO(result.csv())))
    assert [r["transfer.fit.steps"] for r in rows] == ["5", "10", "5", "10"]
    assert [float(r["evaluate.mugs-rim.ours.success_rate"]) for r in rows] == [0.5, 0.75, 1.0, 1.0]

    one = compare(client, "surfgrasp", run_ids=[result.rows[1].run_id], patterns=["*"])
    assert one.params == ["experiment", "transfer.candidates.count", "transfer.fit.steps"]
    assert len(one.metrics) == 2
    with pytest.raises(CompareError, match="no sweep 'nope'"):
        compare(client, "surfgrasp", sweep="nope")
    with pytest.raises(CompareError, match="run deadbeef: not found"):
        compare(client, "surfgrasp", run_ids=["deadbeef"])
    with pytest.raises(CompareError, match="no MLflow experiment 'other'"):
        compare(client, "other")


def test_compare_cli_writes_files_and_reports_errors(tmp_path, capsys):
    uri = f"sqlite:///{tmp_path}/mlflow.db"
    client = MlflowClient(uri)
    exp = client.create_experiment("surfgrasp", artifact_location=(tmp_path / "art").as_uri())
    _fake_sweep(client, exp, "s1", [("5", "2", 0.5), ("10", "2", 0.75)])
    md, out_csv = tmp_path / "cmp.md", tmp_path / "cmp.csv"
    assert (
        cli_main(
            ["compare", "--tracking-uri", uri, "--sweep", "s1", "--markdown", str(md), "--csv", str(out_csv)]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert "transfer.fit.steps" in printed and "0.75" in printed
    assert md.read_text().startswith("|") and out_csv.read_text().startswith("run_id,name,status")
    assert cli_main(["compare", "--tracking-uri", uri, "--sweep", "missing"]) == 2
    assert "no sweep 'missing'" in capsys.readouterr().err


def test_differing_params_counts_missing_keys():
    from surfgrasp.sweep.compare import RunRow

    rows = [
        RunRow("a", "", "FINISHED", {"x": "1", "y": "2"}, {}),
        RunRow("b", "", "FINISHED", {"x": "1"}, {}),
    ]
    assert differing_params(rows) == ["y"]


def test_cluster_configs_compose(monkeypatch):
    """docs/cluster.md's switches: the SLURM launcher and the tracking server."""
    monkeypatch.setenv("SURFGRASP_MLFLOW_URI", "http://mlflow-host:5000")
    monkeypatch.setenv("SURFGRASP_SLURM_PARTITION", "cpu")
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
            cfg = compose(
                config_name="sweep",
                overrides=["hydra/launcher=slurm", "tracking=server"],
                return_hydra_config=True,
            )
    finally:
        GlobalHydra.instance().clear()
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert (launcher.cpus_per_task, launcher.mem_gb, launcher.partition) == (2, 24, "cpu")
    pipeline, text, _ = split_config(OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"]), "test")
    assert pipeline.tracking.tracking_uri == "http://mlflow-host:5000"
    assert "mlflow-host" in text


def test_every_stage_can_use_the_run_cache():
    """DVC leaves a stage out of its run cache when an ordinary output is uncached or
    persistent (dvc/stage/__init__.py, dvc/stage/cache.py); sweeps would then rerun it."""
    import yaml

    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    assert stages
    for name, stage in stages.items():
        stage = stage.get("do", stage)
        for out in stage.get("outs", []):
            if isinstance(out, dict):
                ((path, opts),) = out.items()
                assert opts.get("cache", True) and not opts.get("persist", False), f"{name}: {path}"
