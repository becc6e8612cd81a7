"""conf/ is the single source of truth: params.yaml is its composition, typed by the schema."""

import shutil
from dataclasses import asdict

import pytest
from omegaconf import OmegaConf

from surfgrasp.config.compose import ConfigError, compose_config, load_params, main, to_yaml
from surfgrasp.objects.params import FamilyParams


def test_committed_params_yaml_is_the_composition_of_conf(root):
    committed = (root / "params.yaml").read_text(encoding="utf-8")
    assert committed == to_yaml(compose_config(conf_dir=root / "conf")), (
        "params.yaml is out of date with conf/: run `python -m surfgrasp.config.compose`"
    )


@pytest.mark.parametrize("experiment", ["demo", "smoke", "paper"])
def test_every_experiment_composes_and_validates(root, experiment):
    cfg = compose_config([f"experiment={experiment}"], root / "conf")
    assert cfg.data.prepare.counts.mug.train > 0


@pytest.mark.parametrize("experiment", ["demo", "smoke", "paper"])
def test_cups_and_pitchers_train_the_handle_and_rim_models_and_have_their_own_handle_rows(root, experiment):
    """Training cups and pitchers (the demo and paper runs) widen the handle and rim models,
    placed by size; the NDF baseline keeps to mugs, as its paper. A val object for each (tune
    and the NOCS representative need one) and test objects; one handle row each."""
    cfg = compose_config([f"experiment={experiment}"], root / "conf")
    for family, row in (("cup", "cups-handle"), ("pitcher", "pitchers-handle")):
        count = cfg.data.prepare.counts[family]
        assert (count.train > 0) == (experiment != "smoke") and count.val >= 1 and count.test >= 1
        assert cfg.data.prepare.grasp_locations[family] == "ring"
        assert dict(cfg.transfer.rows[row]) == {
            "families": [family],
            "surface": "handle",
            "group": "",
            "expert": False,
        }
        for surface in ("handle", "rim"):
            spec = cfg.train.surfaces[surface]
            assert family in spec.families and spec.place_by_size and not spec.pre_aligned
        assert family not in cfg.ndf.train.families
    # the handle's anchor: a train mug of the experiment (docs/method.md#training)
    anchor = cfg.train.surfaces.handle.anchor
    assert anchor.startswith("mug_train_") and int(anchor[-3:]) < cfg.data.prepare.counts.mug.train
    assert cfg.train.surfaces.handle.size_quantile == cfg.transfer.candidates.size_quantile
    if experiment != "smoke":
        assert (cfg.data.prepare.counts.cup.val, cfg.data.prepare.counts.cup.test) == (6, 12)
        assert (cfg.data.prepare.counts.pitcher.val, cfg.data.prepare.counts.pitcher.test) == (6, 12)


def test_paper_experiment_uses_the_paper_counts(root):
    cfg = compose_config(["experiment=paper"], root / "conf")
    assert cfg.data.prepare.counts.mug.train == 64
    assert cfg.data.prepare.counts.bowl.test == 65
    assert cfg.data.sdf.num_samples == 500_000


def test_unknown_override_key_is_named(root):
    with pytest.raises(ConfigError, match=r"unknown config key 'data.sdf.num_sampels'"):
        compose_config(["+data.sdf.num_sampels=10"], root / "conf")


def test_misspelt_key_in_a_conf_file_is_named(root, tmp_path):
    conf = tmp_path / "conf"
    shutil.copytree(root / "conf", conf)
    path = conf / "tracking" / "default.yaml"
    path.write_text(path.read_text().replace("rerun:", "rerunn:"))
    with pytest.raises(ConfigError, match=r"tracking.rerunn"):
        compose_config(conf_dir=conf)


def test_wrong_type_is_named(root):
    with pytest.raises(ConfigError, match=r"data.sdf.num_samples"):
        compose_config(["data.sdf.num_samples=many"], root / "conf")


def test_load_params_names_the_file_and_key(root, tmp_path):
    cfg = OmegaConf.load(root / "params.yaml")
    cfg.data.prepare.counts.mug.trian = 3
    bad = tmp_path / "params.yaml"
    bad.write_text(OmegaConf.to_yaml(cfg))
    with pytest.raises(ConfigError, match=r"params.yaml: unknown config key 'data.prepare.counts.mug.trian'"):
        load_params(bad)
    with pytest.raises(FileNotFoundError, match="nowhere.yaml"):
        load_params(tmp_path / "nowhere.yaml")


def test_check_mode_detects_a_stale_params_file(root, tmp_path, monkeypatch):
    monkeypatch.chdir(root)
    stale = tmp_path / "params.yaml"
    stale.write_text((root / "params.yaml").read_text().replace("num_samples: 100000", "num_samples: 1"))
    assert main(["--check", "--output", str(stale)]) == 1
    assert main(["--output", str(stale)]) == 0
    assert main(["--check", "--output", str(stale)]) == 0


def test_family_defaults_in_conf_match_the_library_defaults(root):
    """Library callers (tests, notebooks) and the pipeline generate the same objects."""
    conf = OmegaConf.to_container(OmegaConf.load(root / "conf" / "data" / "families" / "default.yaml"))
    assert conf == asdict(FamilyParams())


def test_stage_params_are_the_selected_subtrees_and_a_missing_key_is_named(root):
    """What a stage logs to MLflow as its params: plain values of each dotted key."""
    from surfgrasp.pipeline.session import select

    cfg = load_params(root / "params.yaml")
    got = select(cfg, ["train.seed", "ndf.model", "device"])
    assert got["train.seed"] == cfg.train.seed and got["device"] == cfg.device
    assert got["ndf.model"] == OmegaConf.to_container(OmegaConf.structured(cfg.ndf.model))
    assert isinstance(got["ndf.model"], dict)
    with pytest.raises(KeyError, match="no key 'ndf.nowhere'"):
        select(cfg, ["train.seed", "ndf.nowhere"])
