"""snakectl: transverse-function feedback control of a three-segment wheeled snake.

The package is layered, lower layers knowing nothing of higher ones::

    core, lie < kinematics < control, reference < plants < sim < analysis < io < study, envs < api < cli

The names below are the public way in for scripts, notebooks (``docs/python.md``) and extensions
(``docs/extending.md``); they are loaded on first use, so that importing a low layer does not
import the high ones.
"""

from importlib import import_module

_PUBLIC = {
    "register": "snakectl.core.registry",
    "unregister": "snakectl.core.registry",
    "Spec": "snakectl.core.spec",
    "StopReason": "snakectl.core.stop",
    "Controller": "snakectl.control.base",
    "ControllerBase": "snakectl.control.base",
    "CompiledController": "snakectl.control.base",
    "ContinuousForm": "snakectl.control.base",
    "Observation": "snakectl.control.base",
    "Signals": "snakectl.control.base",
    "Plant": "snakectl.plants.base",
    "PlantError": "snakectl.plants.base",
    "Geometry": "snakectl.plants.base",
    "STATE": "snakectl.plants.base",
    "MetricTerm": "snakectl.analysis.metrics.base",
    "MetricSpec": "snakectl.analysis.metrics.base",
    "Stage": "snakectl.sim.channel",
    "STAGE": "snakectl.control.loop",
    "MetricContext": "snakectl.analysis.metrics.base",
    "Scenario": "snakectl.io.scenario",
    "run_scenario": "snakectl.io.run",
    "ScenarioError": "snakectl.io.errors",
    "RunWriteError": "snakectl.io.errors",
    "load_scenario": "snakectl.api.scenario",
    "run": "snakectl.api.run",
    "Run": "snakectl.api.run",
    "check": "snakectl.api.check",
    "Check": "snakectl.api.check",
    "sweep": "snakectl.api.study",
    "Study": "snakectl.api.study",
    "compare": "snakectl.api.compare",
    "Comparison": "snakectl.api.compare",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name):
    if name in _PUBLIC:
        return getattr(import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'snakectl' has no attribute {name!r}")
