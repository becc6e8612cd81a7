"""Compose conf/ into one validated config, and keep params.yaml in sync with it.

DVC composes conf/config.yaml into params.yaml itself during ``dvc exp run -S``
(``hydra.enabled``); this module composes the same way (same Hydra call, same YAML
dump) so that the committed params.yaml can be checked and rewritten.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigKeyError, MissingMandatoryValue, ValidationError

from surfgrasp import io
from surfgrasp.artifacts import find_root
from surfgrasp.config.schema import Config

log = logging.getLogger(__name__)


class ConfigError(ValueError):
    """A config file does not match the schema (unknown key, wrong type, missing value)."""


def validate(cfg: DictConfig, source: str) -> Config:
    """Check ``cfg`` against the schema and return it as typed dataclasses.

    Raises ConfigError naming ``source`` and the offending key.
    """
    return typed(Config, cfg, source)


def typed(schema: type, node: Any, source: str, prefix: str = "") -> Any:
    """``node`` merged onto the dataclass ``schema`` and converted to it; ConfigError names
    ``source`` and the offending key (``prefix`` + its path, e.g. 'sweep.')."""
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(schema), node))
    except ConfigKeyError as err:
        raise ConfigError(f"{source}: unknown config key '{prefix}{err.full_key}' ({err.msg})") from err
    except MissingMandatoryValue as err:
        raise ConfigError(f"{source}: missing value for '{prefix}{err.full_key}'") from err
    except ValidationError as err:
        raise ConfigError(f"{source}: bad value for '{prefix}{err.full_key}': {err.msg}") from err


def compose_config(overrides: Sequence[str] = (), conf_dir: Path | None = None) -> DictConfig:
    """Compose conf/config.yaml with Hydra override strings, resolved, like DVC does."""
    conf_dir = (conf_dir or find_root() / "conf").resolve()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(conf_dir), version_base=None):
            cfg = compose(config_name="config", overrides=list(overrides))
    finally:
        GlobalHydra.instance().clear()
    OmegaConf.resolve(cfg)
    validate(cfg, str(conf_dir))
    return cfg


def to_yaml(cfg: DictConfig) -> str:
    """The exact text DVC's Hydra integration writes to params.yaml."""
    return OmegaConf.to_yaml(cfg)


def load_params(path: Path) -> Config:
    """Load params.yaml (or any composed config) as typed, validated dataclasses."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: config file not found")
    return validate(OmegaConf.load(path), str(path))


def main(argv: Sequence[str] | None = None) -> int:
    """`surfgrasp-config [--check] [overrides...]`: write or check params.yaml."""
    parser = argparse.ArgumentParser(description="Compose conf/ into params.yaml.")
    parser.add_argument("--check", action="store_true", help="fail if params.yaml is out of date")
    parser.add_argument("--output", type=Path, default=None, help="default: <root>/params.yaml")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. experiment=smoke")
    args = parser.parse_args(argv)
    root = find_root()
    output = args.output or root / "params.yaml"
    text = to_yaml(compose_config(args.overrides, root / "conf"))
    if args.check:
        current = output.read_text(encoding="utf-8") if output.is_file() else ""
        if current != text:
            log.error("%s is out of date with conf/: run `surfgrasp config`", output)
            return 1
        return 0
    io.write_text(output, text)
    log.info("wrote %s", output)
    return 0


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO)
    sys.exit(main())
