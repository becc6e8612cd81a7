"""Every numeric config value has a declared range, checked when the config is composed or
loaded; a bad config is one line and exit status 2, at compose and at stage start."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from surfgrasp.config.compose import EXIT_BAD_CONFIG, ConfigError, compose_config, load_params, main
from surfgrasp.config.ranges import Range, nonneg, range_errors, unranged_fields
from surfgrasp.config.schema import Config


def test_every_numeric_field_declares_a_range():
    assert unranged_fields(Config) == []


@dataclass
class _Inner:
    ok: int = nonneg(0)
    bare: float = 1.0
    values: list[int] = None  # type: ignore[assignment]


@dataclass
class _Outer:
    inner: _Inner = None  # type: ignore[assignment]
    rows: dict[str, _Inner] = None  # type: ignore[assignment]


def test_the_coverage_check_finds_an_undeclared_field():
    assert unranged_fields(_Outer) == ["inner.bare", "inner.values", "rows.<name>.bare", "rows.<name>.values"]


@pytest.mark.parametrize(
    "override, message",
    [
        ("data.prepare.counts.mug.train=-3", "data.prepare.counts.mug.train = -3: must be >= 0"),
        ("data.sdf.num_samples=0", "data.sdf.num_samples = 0: must be >= 1"),
        ("data.sdf.near_fraction=1.5", "data.sdf.near_fraction = 1.5: must be in [0, 1]"),
        (
            "train.surfaces.handle.sphere_radius_m=0.0",
            "train.surfaces.handle.sphere_radius_m = 0.0: must be > 0",
        ),
        ("transfer.fit.loss.w_sdf=nan", "transfer.fit.loss.w_sdf = nan: must be >= 0"),
        ("transfer.precision.timing_counts=[8,0]", "transfer.precision.timing_counts[1] = 0: must be >= 1"),
        ("tune.sphere_radius=[0.25,-0.1]", "tune.sphere_radius[1] = -0.1: must be > 0"),
        (
            "transfer.precision.candidates.se3_std=-1",
            "transfer.precision.candidates.se3_std = -1.0: must be >= 0",
        ),
        (
            "data.prepare.families.mug.height_m=[0.12,0.08]",
            "data.prepare.families.mug.height_m = [0.12, 0.08]: must be [low, high] with low <= high",
        ),
        ("sim.scan.fov_y_rad=4.0", "sim.scan.fov_y_rad = 4.0: must be in (0, 3.14159)"),
        ("sim.scan_processes=0", "sim.scan_processes = 0: must be >= 1"),
        ("transfer.nocs.scan_yaws=-1", "transfer.nocs.scan_yaws = -1: must be >= 0"),
        ("ndf.transfer.encode_repeats=0", "ndf.transfer.encode_repeats = 0: must be >= 1"),
        # relations between fields and names that become paths (issue 42), at compose time
        (
            "inputs.min_object_size_m=0.9",
            "inputs.min_object_size_m = 0.9: must be below max_object_size_m = 0.8",
        ),
        (
            "train.surfaces.handle.anchor=..",
            (
                "train.surfaces.handle.anchor = '..': must be a name of letters, digits, '_', '-' and '.' "
                "(at most 128, not starting with '.', no '..'): it becomes a file name"
            ),
        ),
        (
            "data.prepare.external=[{path: x.obj, family: mug, name: ../../x}]",
            (
                "data.prepare.external[0].name = '../../x': must be a name of letters, digits, '_', '-' and "
                "'.' (at most 128, not starting with '.', no '..'): it becomes a file name"
            ),
        ),
        (
            "sim.object_friction=[0.7,0.3]",
            "sim.object_friction = [0.7, 0.3]: must be [low, high] with low <= high",
        ),
        ("sim.parts.handle.position_tol_m=0", "sim.parts.handle.position_tol_m = 0.0: must be > 0"),
    ],
)
def test_a_value_out_of_range_is_one_line_naming_key_value_and_range(root, override, message):
    with pytest.raises(ConfigError) as err:
        compose_config([override], root / "conf")
    text = str(err.value)
    assert text.endswith(message) and "\n" not in text


def test_in_range_values_and_unset_optionals_pass(root):
    cfg = compose_config(["data.prepare.counts.mug.train=0", "data.sdf.near_fraction=1.0"], root / "conf")
    assert cfg.data.prepare.counts.mug.train == 0
    typed = load_params(root / "params.yaml")
    unset = [source for source in typed.data.prepare.external if source.scale is None]
    assert unset and range_errors(typed) == []


def test_range_text():
    assert str(Range(ge=0)) == ">= 0" and str(Range(gt=0, lt=1)) == "in (0, 1)"
    assert str(Range()) == "a finite number"
    assert not Range().holds(float("inf")) and Range(ge=-1).holds(-1)


def test_load_params_checks_ranges_and_names_the_file(root, tmp_path):
    cfg = OmegaConf.load(root / "params.yaml")
    cfg.evaluate.processes = 0
    bad = tmp_path / "params.yaml"
    bad.write_text(OmegaConf.to_yaml(cfg))
    with pytest.raises(ConfigError, match=r"params.yaml: evaluate.processes = 0: must be >= 1$"):
        load_params(bad)


def test_broken_yaml_is_one_line_naming_the_file_and_line(tmp_path):
    bad = tmp_path / "params.yaml"
    bad.write_text("seed: 0\ndata: [unclosed\n")
    with pytest.raises(ConfigError) as err:
        load_params(bad)
    assert str(err.value).startswith(f"{bad}: not valid YAML at line 3, column 1 (") and "\n" not in str(
        err.value
    )


@pytest.mark.parametrize(
    "override, needle",
    [
        ("data.prepare.counts.mug.train=-3", "data.prepare.counts.mug.train = -3: must be >= 0"),
        ("data.sdf.num_samples=lots", "bad value for 'data.sdf.num_samples'"),
        ("+data.sdf.num_sampels=3", "unknown config key 'data.sdf.num_sampels'"),
        ("data.sdf.num_sampels=3", "data.sdf.num_sampels"),
        ("experiment=nope", "experiment/nope"),
    ],
)
def test_compose_command_exits_2_with_one_line_and_writes_nothing(
    root, tmp_path, monkeypatch, capsys, override, needle
):
    monkeypatch.chdir(root)
    out = tmp_path / "params.yaml"
    assert main(["--output", str(out), override]) == EXIT_BAD_CONFIG == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def _stage_workspace(root: Path, dest: Path, params_text: str) -> Path:
    """A minimal workspace for a stage: the root markers and a params.yaml."""
    dest.mkdir()
    for marker in ("dvc.yaml", "pyproject.toml"):
        (dest / marker).write_text((root / marker).read_text())
    (dest / "params.yaml").write_text(params_text)
    return dest


def _run_prepare(root: Path, ws: Path, **env: str) -> subprocess.CompletedProcess:
    """stages/prepare.py run in ``ws`` as DVC would, no trace, ``env`` added to the environment."""
    full = {**os.environ, "PYTHONPATH": str(root), "RERUN": "off", **env}
    full.pop("DVC_ROOT", None)
    if "SURFGRASP_TRACEBACK" not in env:
        full.pop("SURFGRASP_TRACEBACK", None)
    return subprocess.run(
        [sys.executable, str(root / "stages" / "prepare.py")],
        cwd=ws,
        env=full,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _bad_params(root: Path, kind: str) -> str:
    cfg = OmegaConf.load(root / "params.yaml")
    if kind == "range":
        cfg.data.prepare.counts.mug.train = -3
    elif kind == "unknown":
        cfg.data.prepare.counts.mug.trian = 3
    elif kind == "type":
        cfg.data.prepare.seed = "many"
    else:
        return "data: [unclosed\n"
    return OmegaConf.to_yaml(cfg)


@pytest.mark.parametrize(
    "kind, needle",
    [
        ("range", "data.prepare.counts.mug.train = -3: must be >= 0"),
        ("unknown", "unknown config key 'data.prepare.counts.mug.trian'"),
        ("type", "bad value for 'data.prepare.seed'"),
        ("yaml", "not valid YAML at line"),
    ],
)
def test_a_stage_given_a_bad_params_yaml_exits_2_with_one_line(root, tmp_path, kind, needle):
    ws = _stage_workspace(root, tmp_path / "ws", _bad_params(root, kind))
    before = sorted(p.name for p in ws.iterdir())
    out = _run_prepare(root, ws)
    assert out.returncode == 2, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith("stage prepare: error: ") and needle in lines[-1]
    assert "Traceback" not in out.stderr
    assert sorted(p.name for p in ws.iterdir()) == before  # no outputs, no MLflow store, no trace


def test_train_stage_with_an_unknown_surface_exits_2(root, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(root)}
    out = subprocess.run(
        [sys.executable, str(root / "stages" / "train.py"), "spout"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2 and out.stderr.strip().splitlines()[-1] == (
        "stage train: error: unknown surface 'spout'; expected one of handle, rim, cylinder"
    )
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_split_to_sample_names_the_allowed_ones(root):
    with pytest.raises(ConfigError) as err:
        compose_config(["data.sdf.splits=[train,tset]"], root / "conf")
    assert str(err.value).endswith(
        "bad value for 'data.sdf.splits[1]': Invalid value 'tset', expected one of [train, val, test]"
    )


# A handle grasp whose origin has two coordinates.
BAD_ORIGIN = (
    "handle:\n  origin_m: [0.0, 0.0]\n  approach: [-1, 0, 0]\n  closing: [0, 1, 0]\n  opening_m: 0.02\n"
)


def _params_with_external(root: Path, external: dict) -> str:
    """params.yaml with no procedural objects, no MLflow and one external source."""
    cfg = OmegaConf.load(root / "params.yaml")
    for family in cfg.data.prepare.counts:
        for split in ("train", "val", "test"):
            cfg.data.prepare.counts[family][split] = 0
    cfg.data.prepare.external = [external]
    cfg.tracking.mlflow = False
    return OmegaConf.to_yaml(cfg)


@pytest.mark.parametrize(
    "external, annotation, needle",
    [
        (
            {"path": "nosuchpackage:mug.obj", "family": "mug", "split": "test"},
            None,
            "package 'nosuchpackage' is not installed (tools/setup.sh installs",
        ),
        (  # read before the mesh is imported
            {"path": "pybullet_data:objects/mug.obj", "family": "mug", "split": "test", "grasps": "mug.yaml"},
            BAD_ORIGIN,
            "mug.yaml: handle.origin_m must be a list of 3 finite numbers",
        ),
    ],
    ids=["missing-package", "malformed-annotation"],
)
def test_stage_prepare_given_a_bad_external_source_exits_2_with_one_line(
    root, tmp_path, external, annotation, needle
):
    """A source the config names but prepare cannot use: one line that names it, exit 2, no
    data/meshes; SURFGRASP_TRACEBACK=1 shows the traceback instead."""
    ws = _stage_workspace(root, tmp_path / "ws", _params_with_external(root, external))
    if annotation is not None:
        (ws / "mug.yaml").write_text(annotation)
    out = _run_prepare(root, ws)
    assert out.returncode == 2, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith("stage prepare: error: data.prepare.external: "), lines[-1]
    assert needle in lines[-1] and "Traceback" not in out.stderr
    assert not (ws / "data" / "meshes").exists()
    shown = _run_prepare(root, ws, SURFGRASP_TRACEBACK="1")
    assert shown.returncode == 1 and "Traceback" in shown.stderr and needle in shown.stderr
