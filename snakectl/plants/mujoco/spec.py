"""Settings of the MuJoCo plant: what a scenario's ``plant: {type: mujoco, ...}`` holds.

The model's geometry, masses, contact and solver settings, actuators, and the plant's own
settings (settling, slip log, tip-over limit, command filter). The defaults are each from a
measurement (README, "MuJoCo contact physics").
"""

from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal

from pydantic import Field, ValidationInfo, field_validator

from snakectl.core.spec import NonNegativeFloat, PositiveFloat, Spec
from snakectl.plants.base import Geometry

_DEFAULT = Geometry()
#: Width of a wheel, m: visual, and used for its inertia (fixed: it does not affect the contact).
WHEEL_WIDTH = _DEFAULT.wheel_width
#: Radius of the segment capsules, m (visual; also used for their inertia).
LINK_RADIUS = _DEFAULT.link_radius
#: The three segments, tail to head.
SEGMENTS = ("tail", "mid", "head")
#: The six wheels in the fixed order of every per-wheel array (the slip log's, the recording's).
WHEELS = ("tail_left", "tail_right", "mid_left", "mid_right", "head_left", "head_right")


class MujocoPlantSpec(Spec):
    """The snake in MuJoCo (``models/scene.xml``, edited to these values)."""

    type: Literal["mujoco"] = "mujoco"
    """``mujoco``: the MJCF snake of ``models/`` on MuJoCo contact physics."""
    link_length: PositiveFloat = _DEFAULT.link_length
    """Axle-to-adjacent-joint distance L, m (the controller's model assumes 1)."""
    wheel_radius: PositiveFloat = _DEFAULT.wheel_radius
    """Wheel radius, m; also the height of the axles above the floor."""
    track: Annotated[float, Field(gt=WHEEL_WIDTH, allow_inf_nan=False)] = _DEFAULT.track
    """Distance between the two wheels of an axle, m (more than the wheel width, 0.04 m)."""
    segment_mass: PositiveFloat = 2.5
    """Mass per segment, kg, wheels excluded."""
    wheel_mass: PositiveFloat = 0.25
    """Mass per wheel, kg."""
    friction: PositiveFloat = 1.0
    """Sliding friction coefficient of the wheel-floor contact (wheels and floor both get it; MuJoCo uses the
    larger).
    """
    torsional_friction: NonNegativeFloat = 0.005
    """Torsional friction (inactive with condim 3), m."""
    rolling_friction: NonNegativeFloat = 1e-4
    """Rolling friction (inactive with condim 3), m."""
    timestep: Annotated[float, Field(gt=0.0, le=0.01)] = 0.001
    """Physics timestep, s (<= 0.01); the control period must be a whole number of timesteps."""
    integrator: Literal["Euler", "implicit", "implicitfast", "RK4"] = "Euler"
    """``Euler``, ``implicit``, ``implicitfast`` or ``RK4``."""
    cone: Literal["elliptic", "pyramidal"] = "elliptic"
    """Friction cone, ``elliptic`` or ``pyramidal``."""
    solref_timeconst: PositiveFloat | None = None
    """Contact time constant, s, at least 2 x timestep (MuJoCo raises smaller values to it); null for 2 x
    timestep, the stiffest MuJoCo allows.
    """
    solref_dampratio: PositiveFloat = 1.0
    """Contact damping ratio (1 = critical)."""
    kv: PositiveFloat = 50.0
    """Gain of the joint-velocity actuators, N m s/rad (a soft servo: a step of the command is a small torque
    impulse).
    """
    ctrl_limit: PositiveFloat = 40.0
    """Joint-rate command range +-, rad/s."""
    force_limit: PositiveFloat = 300.0
    """Actuator torque range +-, N m."""
    settle_s: NonNegativeFloat = 1.0
    """Time on the wheels at zero command before t = 0, s."""
    slip_rate_hz: PositiveFloat | None = None
    """Rate of the slip log, Hz; null for every physics step."""
    tilt_limit_rad: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = 0.5
    """A segment tilting more than this stops the run (``tipped_over``), rad."""
    slew_limit: PositiveFloat | None = None
    """Largest rate of change of the joint-rate command, rad/s^2 (a drive's acceleration limit); null for
    none.
    """
    hold_gain: Annotated[float, Field(ge=0.0, le=200.0)] = 20.0
    """Joint-angle hold around the velocity servos, 1/s: the command integrated into a reference angle, ``u +
    hold_gain (phi_ref - phi)`` sent (0: plain velocity servo).
    """

    #: Only the kinematic plant is the ODE a continuous-time run integrates.
    supports_continuous: ClassVar[bool] = False

    @field_validator("solref_timeconst")
    @classmethod
    def _stiffest_allowed(cls, value, info: ValidationInfo):
        dt = info.data.get("timestep")
        if value is not None and dt is not None and value < 2.0 * dt * (1.0 - 1e-12):
            raise ValueError(
                f"must be null or at least 2 x timestep = {2.0 * dt:g} s (MuJoCo raises smaller values to it)"
            )
        return value

    @property
    def solref(self) -> tuple[float, float]:
        """The contact solref (time constant s, damping ratio) that the model gets."""
        tc = 2.0 * self.timestep if self.solref_timeconst is None else float(self.solref_timeconst)
        return (tc, float(self.solref_dampratio))

    def control_period_problem(self, dt: float) -> str | None:
        """Why a control period dt (s) cannot drive this plant, or None if it can."""
        try:
            physics_substeps(dt, self.timestep)
        except ValueError as exc:
            return str(exc)
        return None


def physics_substeps(dt: float, timestep: float) -> int:
    """The number of physics steps in one control period: the rule that a command is held for
    a whole number of physics timesteps, in one place.

    Parameters
    ----------
    dt : float
        Control period, s.
    timestep : float
        Physics timestep, s.

    Returns
    -------
    int
        ``dt / timestep``, at least 1.

    Raises
    ------
    ValueError
        If dt is not a whole number (>= 1) of timesteps.
    """
    ratio = dt / timestep
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        raise ValueError(
            f"the control period {dt:.6g} s is not a whole number of physics timesteps "
            f"({timestep:g} s), so a command could not be held for exactly one period"
        )
    return max(1, round(ratio))


__all__ = ["LINK_RADIUS", "WHEEL_WIDTH", "MujocoPlantSpec", "physics_substeps"]
