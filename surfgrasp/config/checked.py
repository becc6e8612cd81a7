"""The ``${surfgrasp.validate:}`` resolver: composing conf/ checks the whole config.

conf/config.yaml sets ``validated: ${surfgrasp.validate:}``. Resolving it validates the
rest of the composed config against the typed schema and its value ranges
(``compose.validate``), so every composition - ``surfgrasp config``, ``surfgrasp sweep`` and
DVC's own in ``dvc exp run -S`` - fails on a bad value, an unknown key or a missing one
before anything is written. For DVC that is the point: it composes and writes params.yaml
itself while stashing the experiment, and a failure there leaves the workspace as it was,
whereas a stage failing later has already had its outputs deleted (docs/faults.md).

DVC's Python process learns the resolver from the Hydra plugin module
hydra_plugins/surfgrasp_config (Hydra imports every ``hydra_plugins`` module when it starts;
DVC puts the project root on the plugin path).
"""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import InterpolationResolutionError

from surfgrasp.config.compose import ConfigError, validate

RESOLVER = "surfgrasp.validate"
KEY = "validated"  # the top-level key that carries the resolver; true once resolved
# Nodes of a composition that are not pipeline config: `surfgrasp sweep`'s settings, Hydra's.
_NOT_PIPELINE = (KEY, "sweep", "hydra")


class ComposeError(ConfigError, InterpolationResolutionError):
    """A ConfigError that OmegaConf passes through unchanged (it wraps other exceptions)."""


def _validate_root(*, _root_: DictConfig) -> bool:
    pipeline = OmegaConf.masked_copy(_root_, [k for k in _root_ if k not in _NOT_PIPELINE])
    try:
        OmegaConf.resolve(pipeline)
        validate(pipeline, "composed config (conf/ + overrides)")
    except ConfigError as err:  # DVC prints an error with its causes: one line, no chain
        raise ComposeError(str(err).splitlines()[0]) from None
    return True


def register() -> None:
    """Register the resolver (idempotent)."""
    if not OmegaConf.has_resolver(RESOLVER):
        OmegaConf.register_new_resolver(RESOLVER, _validate_root)
