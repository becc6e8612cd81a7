"""Settings of `surfgrasp sweep` (conf/sweep.yaml's ``sweep:`` node).

They never reach params.yaml: a job's pipeline config is the composition minus this node.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import MISSING, DictConfig

from surfgrasp.config.compose import ConfigError, typed

_DVC_LINK_TYPES = ("reflink", "hardlink", "symlink", "copy")


@dataclass
class SweepSettings:
    name: str = MISSING  # MLflow name of the sweep's parent run; "" = "sweep <sweep id>"
    targets: list[str] = field(default_factory=list)  # `dvc repro` targets; [] = whole pipeline
    cache_dir: str = MISSING  # DVC cache every job shares; "" = the project's .dvc/cache
    cache_type: list[str] = field(default_factory=list)  # DVC cache.type: how jobs check outputs out
    keep_workspace: bool = MISSING  # keep each job's project copy (outputs are in the cache anyway)


def sweep_settings(node: DictConfig | None, source: str) -> SweepSettings:
    """Validate the ``sweep:`` node; ConfigError names the key."""
    if node is None:
        raise ConfigError(f"{source}: no 'sweep' settings (compose conf/sweep.yaml)")
    out: SweepSettings = typed(SweepSettings, node, source, prefix="sweep.")
    bad = [t for t in out.cache_type if t not in _DVC_LINK_TYPES]
    if bad or not out.cache_type:
        raise ConfigError(
            f"{source}: sweep.cache_type {out.cache_type} must list some of {', '.join(_DVC_LINK_TYPES)}"
        )
    return out
