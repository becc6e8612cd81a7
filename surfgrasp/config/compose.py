"""Compose conf/ into one validated config, and keep params.yaml in sync with it.

DVC composes conf/config.yaml into params.yaml itself during ``dvc exp run -S``
(``hydra.enabled``); this module composes the same way (same Hydra call, same YAML
dump) so that the committed params.yaml can be checked and rewritten.

conf/config.yaml sets ``validated: ${surfgrasp.validate:}``: resolving it validates the rest
of the composition (``register_resolver``), so every composition fails on a bad value before
anything is written - DVC's included, which learns the resolver from the Hydra plugin module
hydra_plugins/surfgrasp_config and composes while stashing an experiment, where a failure
leaves the workspace as it was (docs/faults.md).
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import (
    ConfigKeyError,
    InterpolationResolutionError,
    MissingMandatoryValue,
    OmegaConfBaseException,
    ValidationError,
)

from surfgrasp import io
from surfgrasp.artifacts import find_root
from surfgrasp.config.ranges import range_errors
from surfgrasp.config.schema import Config

log = logging.getLogger(__name__)


EXIT_BAD_CONFIG = 2  # exit status of `surfgrasp.config.compose` and of a stage given a bad config


class ConfigError(ValueError):
    """A config file does not match the schema (unknown key, wrong type, missing value, a value
    outside its range); the message is one line naming the source, the key and the problem."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))  # one line, whatever the parser said


def _first_line(text: str) -> str:
    """OmegaConf and Hydra append 'full_key: ...' and hints on further lines."""
    return text.strip().splitlines()[0] if text.strip() else ""


RESOLVER = "surfgrasp.validate"
VALIDATED_KEY = "validated"  # conf/config.yaml's key that carries the resolver; true once resolved
# Nodes of a composition that are not pipeline config: `surfgrasp sweep`'s settings, Hydra's.
_NOT_PIPELINE = (VALIDATED_KEY, "sweep", "hydra")


class ComposeError(ConfigError, InterpolationResolutionError):
    """A ConfigError raised while resolving, which OmegaConf passes on unwrapped."""


def _validate_root(*, _root_: DictConfig) -> bool:
    pipeline = OmegaConf.masked_copy(_root_, [k for k in _root_ if k not in _NOT_PIPELINE])
    try:
        OmegaConf.resolve(pipeline)
        validate(pipeline, "composed config (conf/ + overrides)")
    except ConfigError as err:  # DVC prints an error with its causes: no chain
        raise ComposeError(str(err)) from None
    return True


def register_resolver() -> None:
    """Register ``${surfgrasp.validate:}`` (idempotent)."""
    if not OmegaConf.has_resolver(RESOLVER):
        OmegaConf.register_new_resolver(RESOLVER, _validate_root)


def validate(cfg: DictConfig, source: str) -> Config:
    """Check ``cfg`` against the schema and return it as typed dataclasses.

    Raises ConfigError naming ``source`` and the offending key.
    """
    return typed(Config, cfg, source)


def typed(schema: type, node: Any, source: str, prefix: str = "") -> Any:
    """``node`` merged onto the dataclass ``schema`` and converted to it, every value within
    its declared range (surfgrasp/config/ranges.py); ConfigError names ``source`` and the
    offending key (``prefix`` + its path, e.g. 'sweep.')."""
    try:
        out = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(schema), node))
    except ConfigKeyError as err:
        msg = _first_line(err.msg)
        raise ConfigError(f"{source}: unknown config key '{prefix}{err.full_key}' ({msg})") from err
    except MissingMandatoryValue as err:
        raise ConfigError(f"{source}: missing value for '{prefix}{err.full_key}'") from err
    except ValidationError as err:
        msg = _first_line(err.msg)
        raise ConfigError(f"{source}: bad value for '{prefix}{err.full_key}': {msg}") from err
    except OmegaConfBaseException as err:  # e.g. an interpolation that does not resolve
        key = f"{prefix}{getattr(err, 'full_key', '')}"
        raise ConfigError(f"{source}: bad config at '{key}': {_first_line(str(err))}") from err
    errors = range_errors(out, prefix)
    if errors:
        raise ConfigError(f"{source}: {errors[0]}")
    return out


def compose_config(overrides: Sequence[str] = (), conf_dir: Path | None = None) -> DictConfig:
    """Compose conf/config.yaml with Hydra override strings, resolved, like DVC does."""
    register_resolver()
    conf_dir = (conf_dir or find_root() / "conf").resolve()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(conf_dir), version_base=None):
            cfg = compose(config_name="config", overrides=list(overrides))
        OmegaConf.resolve(cfg)
    except ComposeError:  # the validating resolver's, already one line naming key and value
        raise
    except HydraException as err:  # a malformed override, an unknown key, group or option
        cause = err.__cause__
        if isinstance(cause, ConfigKeyError):
            raise ConfigError(
                f"{conf_dir}: no config key '{cause.full_key}' to override "
                "(prefix the override with '+' to add a key the schema has)"
            ) from err
        raise ConfigError(f"{conf_dir}: {_first_line(str(err)) or type(err).__name__}") from err
    except OmegaConfBaseException as err:
        raise ConfigError(f"{conf_dir}: {_first_line(str(err))}") from err
    finally:
        GlobalHydra.instance().clear()
    validate(cfg, str(conf_dir))
    return cfg


def to_yaml(cfg: DictConfig) -> str:
    """The exact text DVC's Hydra integration writes to params.yaml."""
    return OmegaConf.to_yaml(cfg)


def load_params(path: Path) -> Config:
    """Load params.yaml (or any composed config) as typed, validated dataclasses."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: config file not found")
    try:
        node = OmegaConf.load(path)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ConfigError(f"{path}: not valid YAML{where} ({getattr(err, 'problem', None) or err})") from err
    if not isinstance(node, DictConfig):
        raise ConfigError(f"{path}: not a surfgrasp config (a list, not a mapping of config groups)")
    return validate(node, str(path))


def main(argv: Sequence[str] | None = None) -> int:
    """`surfgrasp-config [--check] [overrides...]`: write or check params.yaml."""
    parser = argparse.ArgumentParser(description="Compose conf/ into params.yaml.")
    parser.add_argument("--check", action="store_true", help="fail if params.yaml is out of date")
    parser.add_argument("--output", type=Path, default=None, help="default: <root>/params.yaml")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. experiment=smoke")
    args = parser.parse_args(argv)
    root = find_root()
    output = args.output or root / "params.yaml"
    try:
        text = to_yaml(compose_config(args.overrides, root / "conf"))
    except ConfigError as err:
        print(f"surfgrasp-config: error: {err}", file=sys.stderr)
        return EXIT_BAD_CONFIG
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
