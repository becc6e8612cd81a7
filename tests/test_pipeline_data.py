"""End to end: `dvc repro` of the whole pipeline on the smoke config, in a project copy."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mlflow.tracking import MlflowClient

from surfgrasp import io
from surfgrasp.config.compose import compose_config, to_yaml
from surfgrasp.tracking.trace import read_entities

pytestmark = pytest.mark.slow


def dvc(project: Path, *args: str) -> str:
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    out = subprocess.run(
        [sys.executable, "-m", "dvc", *args], cwd=project, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def use_overrides(project: Path, *overrides: str) -> None:
    cfg = compose_config(["experiment=smoke", *overrides], project / "conf")
    (project / "params.yaml").write_text(to_yaml(cfg))


def tree_digest(path: Path) -> dict[str, str]:
    return {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def repro(tmp_path_factory):
    """One smoke run of the whole pipeline, shared by the checks below."""
    from tests.conftest import copy_project

    project = copy_project(tmp_path_factory.mktemp("pipeline"))
    use_overrides(project)
    first = dvc(project, "repro")
    return project, first


def test_stages_write_their_outputs(repro):
    project, log = repro
    assert "Running stage 'prepare'" in log and "Running stage 'sample'" in log
    index = io.read_json(project / "data/meshes/index.json")["objects"]
    names = {entry["name"] for entry in index}
    assert "real_pybullet_mug" in names and "mug_train_000" in names
    for entry in index:
        meta = io.read_json(project / "data/meshes" / entry["name"] / "meta.json")
        assert meta["family"] == entry["family"]
        sdf = project / "data/sdf" / f"{entry['name']}.npz"
        if entry["split"] == "test":  # data.sdf.splits: train and val only
            assert not sdf.exists(), sdf
            continue
        arrays = io.load_npz(sdf)
        assert arrays["points"].dtype.name == "float32" and arrays["points"].shape[1] == 3
    metrics = io.read_json(project / "metrics/sample.json")
    sampled = [e for e in index if e["split"] in ("train", "val")]
    assert metrics["objects"] == len(sampled) < len(index) and metrics["samples_per_s"] > 0
    assert metrics["splits"] == ["train", "val"]


def test_val_metrics_splits_yaws_and_ablations(repro):
    """tune writes the val metrics (documented layout, also to MLflow); evaluate's n is
    test objects x scanned yaws; the ablations run on the same objects' first yaw."""
    project, _ = repro
    index = io.read_json(project / "data/meshes/index.json")["objects"]
    seeds = {
        s: {(e["family"], e["seed"]) for e in index if e["split"] == s and e["source"] == "procedural"}
        for s in ("train", "val", "test")
    }
    assert seeds["val"] and seeds["test"] and not (seeds["test"] & (seeds["train"] | seeds["val"]))
    tune = io.read_json(project / "metrics/tune.json")
    assert tune["split"] == "val" and set(tune["chosen"]) >= {"patterns", "surfaces", "max_fit_error"}
    for row, m in tune["rows"].items():
        assert {"success_rate", "ci_low", "ci_high", "post_grasp_motion_cm", "n"} <= set(m)
        assert m["n"] == tune["objects"][row] * tune["yaws"]
    # NOCS's own opening rule, from its val trials: objects x first yaw x yaw errors per surface
    params = yaml.safe_load((project / "params.yaml").read_text())
    nocs_errors = len(params["transfer"]["nocs"]["yaw_errors_deg"])
    assert isinstance(tune["chosen"]["nocs_cloud_opening_surfaces"], list)
    surface_of = {
        "handle": ["mugs-handle", "bags-handle", "cups-handle", "pitchers-handle"],
        "rim": ["mugs-rim", "bowls-rim", "headphones-rim"],
    }
    for s, rows in surface_of.items():
        n = sum(tune["objects"].get(r, 0) for r in rows) * nocs_errors
        assert {rule: m["n"] for rule, m in tune["evidence"]["nocs_opening"][s].items()} == {
            "own": n,
            "cloud": n,
        }
    assert io.read_json(project / "artifacts/tune/choices.json") == tune["chosen"]
    evaluate = io.read_json(project / "metrics/evaluate.json")
    yaws = 3  # conf/sim: sim.scan_yaws
    mugs = sum(e["family"] == "mug" and e["split"] == "test" and not e["group"] for e in index)
    handle = evaluate["mugs-handle"]
    assert handle["ours"]["n"] == mugs * yaws and handle["naive"]["n"] == mugs * yaws
    # the real development set's rows (smoke: its pybullet mug and robosuite can) see only
    # their group, with the annotated grasp (`expert`) beside ours; tune has no val object of them
    for row in ("real-handle", "real-rim", "real-cylinder"):
        assert evaluate[row]["ours"]["n"] == evaluate[row]["expert"]["n"] == yaws, row
        assert row not in tune["rows"]
    assert "expert" not in evaluate["mugs-handle"] and "expert" not in evaluate["cans-cylinder"]
    # NOCS on each object's first scanned yaw (transfer.nocs.scan_yaws: 1): n = objects
    assert all(handle[f"nocs-{e}"]["n"] == mugs for e in (0, 40))
    for method in (
        "ours-ring",
        "candidates-only",
        "ours-yaw0",
        "ours-full",
        "ours-ideal-sensing",
    ):  # conf/ablation: hyper_mode full
        assert handle[method]["n"] == mugs
    # every row's cell: the lift test's parts and the lenient column beside success
    assert {"lift_rate", "on_part_rate", "lenient"} <= set(handle["ours"])
    assert handle["ours"]["success_rate"] <= min(handle["ours"]["lift_rate"], handle["ours"]["on_part_rate"])
    trials = io.read_json(project / "artifacts/evaluate/trials.json")["trials"]
    held = [t for t in trials if t["lifted"]]
    assert held and all(t["mass_kg"] > 0 and 0.3 <= t["friction"] <= 0.7 for t in held)
    # the sensing ablation's scans: test objects' first yaw, mask and exact depth
    tests = [e["name"] for e in index if e["split"] == "test"]
    assert all((project / f"artifacts/scans/{n}__yaw0__ideal.npz").is_file() for n in tests)
    assert "ours-full" in evaluate["mugs-rim"] and "ours-full" not in evaluate["bags-handle"]
    full = io.read_json(project / "artifacts/ablation_models/handle/config.json")
    assert full["hyper"]["mode"] == "full"
    client = MlflowClient(f"sqlite:///{project}/mlflow.db")
    runs = client.search_runs([client.get_experiment_by_name("surfgrasp").experiment_id])
    tune_run = next(r for r in runs if r.data.tags.get("surfgrasp.stage") == "tune")
    assert "rows.mugs-handle.success_rate" in tune_run.data.metrics


def test_runs_are_logged_under_one_parent(repro):
    project, _ = repro
    client = MlflowClient(f"sqlite:///{project}/mlflow.db")
    experiment = client.get_experiment_by_name("surfgrasp")
    runs = client.search_runs([experiment.experiment_id])
    stages = {
        r.data.tags.get("surfgrasp.stage"): r for r in runs if r.data.tags.get("surfgrasp.role") == "stage"
    }
    assert {"prepare", "sample", "train_handle", "train_rim", "train_cylinder"} <= set(stages)
    parents = {r.data.tags["mlflow.parentRunId"] for r in stages.values()}
    assert len(parents) == 1
    sample = stages["sample"]
    assert sample.data.params["data.sdf.num_samples"] == "8000"
    assert sample.data.metrics["objects"] > 0 and "wall_s" in sample.data.metrics
    assert sample.data.tags["surfgrasp.params_hash"]


def test_traces_hold_objects_grasps_and_samples(repro):
    project, _ = repro
    prepare = read_entities(project / "artifacts/traces/prepare.rrd")
    assert any(e.endswith("/grasps/handle") for e in prepare)
    assert any(e.startswith("/world/objects/") and e.endswith("/mesh") for e in prepare)
    sample = read_entities(project / "artifacts/traces/sample.rrd")
    assert any(e.endswith("/samples") for e in sample)


def test_second_repro_does_nothing_and_a_param_reruns_only_downstream(repro):
    project, _ = repro
    before = tree_digest(project / "data/meshes")
    again = dvc(project, "repro")
    assert "Running stage" not in again
    use_overrides(project, "data.sdf.num_samples=6000")
    changed = dvc(project, "repro", "sample")
    assert "Running stage 'sample'" in changed and "Running stage 'prepare'" not in changed
    assert tree_digest(project / "data/meshes") == before


def test_train_stages_write_models_and_metrics(repro):
    from surfgrasp.models.io import load_model

    project, _ = repro
    for surface in ("handle", "rim", "cylinder"):
        metrics = io.read_json(project / f"metrics/train_{surface}.json")
        assert metrics["steps"] == 20
        model_dir = project / "artifacts/models" / surface
        load_model(model_dir)
        demo = io.read_json(model_dir / "demo.json")
        assert demo["surface"] == surface and len(demo["T_obj_demo"]) == 4
        rows = io.read_json(model_dir / "training_grasps.json")["objects"]
        assert rows[0]["name"] == demo["anchor"] and rows[0]["pos_err_cm"] < 1e-6
        # The metrics are those of the written grasps: the median over the non-anchor objects.
        assert metrics["objects"] == len(rows) >= 2
        others = rows[1:]
        assert metrics["grasp_pos_err_median_cm"] == pytest.approx(
            np.median([r["pos_err_cm"] for r in others])
        )
        assert metrics["grasp_rot_err_median_deg"] == pytest.approx(
            np.median([r["rot_err_deg"] for r in others])
        )
        assert any(
            e.endswith("/samples") for e in read_entities(project / f"artifacts/traces/train_{surface}.rrd")
        )


def test_same_seed_gives_byte_identical_outputs(repro, tmp_path):
    from tests.conftest import copy_project

    project, _ = repro
    other = copy_project(tmp_path / "again")
    use_overrides(other, "data.sdf.num_samples=6000")
    dvc(other, "repro", "sample")
    assert tree_digest(other / "data/meshes") == tree_digest(project / "data/meshes")
    assert tree_digest(other / "data/sdf") == tree_digest(project / "data/sdf")


def test_ndf_baseline_reaches_transfer_evaluate_precision_and_report(repro):
    """NDF (docs/ndf.md): trained by train_ndf, run as `ndf` and `ndf-cad` on the mug rows,
    lift-tested by evaluate, in Table 2 per yaw with ours' fields, and in the report."""
    project, log = repro
    assert "Running stage 'train_ndf'" in log
    m = io.read_json(project / "metrics/train_ndf.json")
    assert 0.0 <= m["val_iou"] <= 1.0 and m["training_shapes"] >= 2
    grasps = io.read_json(project / "artifacts/transfer/grasps.json")["grasps"]
    ndf_rows = {g["row"] for g in grasps if g["method"] in ("ndf", "ndf-cad")}
    assert ndf_rows and ndf_rows <= {"mugs-handle", "mugs-rim"}
    ours_scans = {
        (g["row"], g["object"], g["yaw_index"])
        for g in grasps
        if g["method"] == "ours" and g["row"] in ndf_rows
    }
    for method in ("ndf", "ndf-cad"):  # every scanned yaw of every mug-row object
        assert {
            (g["row"], g["object"], g["yaw_index"]) for g in grasps if g["method"] == method
        } == ours_scans
    evaluate = io.read_json(project / "metrics/evaluate.json")
    assert {"ndf", "ndf-cad"} <= set(evaluate["mugs-handle"])
    precision = io.read_json(project / "metrics/precision.json")
    for method in ("ndf", "ndf-cad"):
        assert set(precision[method]) == set(precision["ours"])
        for y, cell in precision[method].items():
            assert set(cell) == set(precision["ours"][y])
    assert precision["ndf_time_s"]["ndf"]["per_transfer_mean"] > 0
    report = (project / "artifacts/report/report.md").read_text()
    assert "paper ndf (CAD points)" in report and "NDF time per transfer" in report


def test_auto_calibrates_on_val_reports_every_rule_and_the_cli_uses_it(repro, tmp_path):
    """Stage auto (pipeline/auto.py): every surface on every val object and the first
    auto.test_objects test objects per family; the calibration.json it writes is what
    `surfgrasp transfer --surface auto` applies inside the project."""
    project, log = repro
    assert "Running stage 'auto'" in log
    index = io.read_json(project / "data/meshes/index.json")["objects"]
    params = yaml.safe_load((project / "params.yaml").read_text())
    families = {f for r in params["transfer"]["rows"].values() for f in r["families"]}
    auto = io.read_json(project / "metrics/auto.json")
    cal = io.read_json(project / "artifacts/auto/calibration.json")
    assert cal["rule"] == auto["rule"] and set(cal["surfaces"]) == set(auto["surfaces"])
    val = [e for e in index if e["split"] == "val" and e["family"] in families]
    assert auto["val"]["objects"] == len(val)
    for split in ("val", "test"):
        m = auto[split]
        assert set(m["rules"]) == {"calibrated_feasible", "calibrated", "raw_feasible", "raw"}
        for summary in m["rules"].values():
            assert summary["n"] == m["objects"] and summary["success_rate"] <= m["oracle"]["success_rate"]
        f = m["feasibility"]
        assert f["working"] + f["failing"] == m["objects"] * len(auto["surfaces"])
    fits = io.read_json(project / "artifacts/auto/fits.json")["objects"]
    rows = params["transfer"]["rows"]
    for s, c in cal["surfaces"].items():
        # calibrated on every val object the surface fitted (a fit whose sphere saw no cloud
        # point has no error), not only on its own rows' objects
        fitted = [o for o in fits if o["split"] == "val" and o["surfaces"][s]["fit_error"] is not None]
        own = {f for r in rows.values() if r["surface"] == s for f in r["families"]}
        assert c["n"] == len(fitted), s
        assert any(o["family"] not in own for o in fitted), s
    # auto.groups: the real set scored apart, every one of its objects, none in val or test
    real = [e["name"] for e in index if e.get("group") == "real"]
    assert real and auto["groups"]["real"]["objects"] == len(real)
    assert {o["object"] for o in fits if o["split"] == "real"} == set(real)
    assert not {o["object"] for o in fits if o["split"] in ("val", "test")} & set(real)
    assert len(fits) == auto["val"]["objects"] + auto["test"]["objects"] + len(real)
    assert all(set(o["surfaces"]) == set(auto["surfaces"]) for o in fits)
    entities = read_entities(project / "artifacts/traces/auto.rrd")
    assert any(e.startswith("/world/val/") and e.endswith("/grasps/handle") for e in entities)
    assert "Choosing the surface (`--surface auto`)" in (project / "artifacts/report/report.md").read_text()

    from surfgrasp.artifacts import load_scan

    cloud = tmp_path / "cloud.npy"
    np.save(cloud, load_scan(project / f"artifacts/scans/{val[0]['name']}__yaw0.npz").scan.points)
    env = {**os.environ, "DVC_ROOT": str(project)}
    out = subprocess.run(
        [sys.executable, "-m", "surfgrasp.cli", "transfer", "--cloud", str(cloud), "--surface", "auto"],
        cwd=project,
        env=env,
        capture_output=True,
        text=True,
    )
    assert out.returncode in (0, 1), out.stderr
    data = json.loads(out.stdout)
    assert data["auto_rule"] == cal["rule"] and set(data["surfaces"]) == set(auto["surfaces"])
    assert all(v["p_success"] is not None for v in data["surfaces"].values())
