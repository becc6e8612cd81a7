"""Hydra plugin module of surfgrasp: registers the ``${surfgrasp.validate:}`` resolver.

Hydra imports every module of the ``hydra_plugins`` namespace package when it initialises,
DVC included when it composes conf/ for ``dvc exp run -S`` (it adds the project root to the
plugin path). Registering the resolver there makes DVC's composition validate the config
(surfgrasp/config/compose.py) before it writes params.yaml. The module defines no Hydra
plugin class; importing it is the whole effect.
"""

from surfgrasp.config.compose import register_resolver

register_resolver()
