"""The foundation every layer may use: the component registry, the strict configuration base
and the reasons a run stops.

Nothing here knows a plant, a controller or a reference: those register themselves in
:mod:`snakectl.core.registry` from their own layers, and the scenario schema, the runner, the
CLI and the error messages read the registry.
"""

from snakectl.core.registry import Component, components, get, register, types
from snakectl.core.spec import Spec
from snakectl.core.stop import StopReason

__all__ = ["Component", "Spec", "StopReason", "components", "get", "register", "types"]
