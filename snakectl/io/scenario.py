"""A validated scenario: its spec, its text, and the components it builds.

The spec is validated by :func:`snakectl.io.loading.load_scenario`; this class derives what the
run needs from it (the time-scaled reference and controller settings, the time grid) and builds
the components through the registry, so that no caller dispatches on a component's type.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from snakectl.core import registry
from snakectl.kinematics.snake import nominal_stance
from snakectl.reference.table import Reference

#: gamma* when the controller's settings have none, rad.
DEFAULT_GAMMA = math.pi / 3

#: Columns of ``timeseries.npz`` that the run itself writes: a controller's diagnostics and
#: derived series may not take these names.
RESERVED_COLUMNS = (
    "t",
    "g",
    "phi",
    "phi_dot",
    "z_norm",
    "g_r",
    "v_r",
    "eta_r",
    "eta_r_dot",
    "phi_r",
    "position_error",
    "heading_error",
    "slip_t",
    "slip_lateral",
    "slip_rolling",
    "slip_normal",
    "slip_friction_use",
    "slip_axle_lateral",
    "slip_speed",
)


class Scenario:
    """A validated scenario and the objects it builds.

    Attributes
    ----------
    path : Path
        The file it came from.
    spec : pydantic model
        The validated content, defaults filled in (:func:`snakectl.io.schema.scenario_model`).
    text : str
        The file's text, as read.
    """

    def __init__(self, path: Path, spec, text: str):
        self.path = path
        self.spec = spec
        self.text = text

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self.spec.name

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.spec.control_rate_hz

    @property
    def time_scale(self) -> float:
        """The slow-down factor s of ``time_scale``."""
        return self.spec.time_scale

    @property
    def duration(self) -> float:
        """Simulated time of the run, s: ``duration`` times the time scale."""
        return self.spec.duration * self.time_scale

    @property
    def rows(self) -> list[tuple[float, float]]:
        """The reference table's rows (t0, t1) on the run's (scaled) time axis, s."""
        s = self.time_scale
        return [(r.t0 * s, r.t1 * s) for r in self.spec.reference.rows]

    @property
    def n_steps(self) -> int:
        """Number of control instants, t = 0 .. duration inclusive."""
        return round(self.duration * self.spec.control_rate_hz) + 1

    @property
    def gamma(self) -> float:
        """gamma*, rad (places R_c on the mid-segment), from the controller's settings."""
        return float(getattr(self.spec.controller, "gamma", DEFAULT_GAMMA))

    def controller_spec(self):
        """The controller's settings on the run's time axis (``time_scaled`` by s)."""
        c = self.spec.controller
        return c if self.time_scale == 1.0 else c.time_scaled(self.time_scale)

    def reference(self) -> Reference:
        """The reference on the run's time axis (times x s, velocities / s, slopes / s^2,
        beta / s^2), which traces the same path as the unscaled one."""
        return self.spec.reference.build(self.gamma, self.time_scale)

    def initial_phi(self) -> np.ndarray:
        """The initial shape, rad."""
        phi = self.spec.initial.phi
        if phi == "nominal":
            return nominal_stance(self.gamma)
        return np.asarray(phi, dtype=float)

    def build_controller(self):
        """The controller, through the registry (not yet reset)."""
        spec = self.controller_spec()
        return registry.get("controller", spec.type).factory(spec)

    def build_plant(self):
        """The plant, through the registry (not yet reset)."""
        spec = self.spec.plant
        return registry.get("plant", spec.type).factory(spec, self.gamma)


__all__ = ["DEFAULT_GAMMA", "RESERVED_COLUMNS", "Scenario"]
