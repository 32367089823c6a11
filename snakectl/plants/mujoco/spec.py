"""Settings of the MuJoCo plant: what a scenario's ``plant: {type: mujoco, ...}`` holds.

The model's geometry, masses, contact and solver settings, actuators, and the plant's own
settings (settling, slip log, tip-over limit, command filter). The defaults are each from a
measurement (README, "MuJoCo contact physics").
"""

from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal

from pydantic import Field, ValidationInfo, field_validator

from snakectl.core.spec import Spec, bounded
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
    link_length: bounded(0.0, 100.0) = _DEFAULT.link_length
    """Axle-to-adjacent-joint distance L, m, at most 100 (the controller's model assumes 1)."""
    wheel_radius: bounded(0.0, 10.0) = _DEFAULT.wheel_radius
    """Wheel radius, m, at most 10; also the height of the axles above the floor."""
    track: bounded(WHEEL_WIDTH, 100.0) = _DEFAULT.track
    """Distance between the two wheels of an axle, m (more than the wheel width, 0.04 m; at most 100)."""
    segment_mass: bounded(0.0, 1e4) = 2.5
    """Mass per segment, kg, wheels excluded, at most 1e4 (the model must compile: MuJoCo refuses masses and
    inertias below 1e-15, checked by ``validate``).
    """
    wheel_mass: bounded(0.0, 1e4) = 0.25
    """Mass per wheel, kg, at most 1e4 (MuJoCo's lower limit as for ``segment_mass``)."""
    friction: bounded(1e-5, 100.0, lo_open=False) = 1.0
    """Sliding friction coefficient of the wheel-floor contact, 1e-5 (MuJoCo's least) to 100 (rubber on
    concrete is about 1); wheels and floor both get it, MuJoCo uses the larger.
    """
    torsional_friction: bounded(0.0, 10.0, lo_open=False) = 0.005
    """Torsional friction (inactive with condim 3), m, at most 10."""
    rolling_friction: bounded(0.0, 10.0, lo_open=False) = 1e-4
    """Rolling friction (inactive with condim 3), m, at most 10."""
    timestep: Annotated[float, Field(gt=0.0, le=0.01)] = 0.001
    """Physics timestep, s (<= 0.01); the control period must be a whole number of timesteps, at most 1e5 of
    them, and a run at most 5e7 physics steps, settling included.
    """
    integrator: Literal["Euler", "implicit", "implicitfast", "RK4"] = "Euler"
    """``Euler``, ``implicit``, ``implicitfast`` or ``RK4``."""
    cone: Literal["elliptic", "pyramidal"] = "elliptic"
    """Friction cone, ``elliptic`` or ``pyramidal``."""
    solref_timeconst: bounded(0.0, 10.0) | None = None
    """Contact time constant, s, at least 2 x timestep (MuJoCo raises smaller values to it) and at most 10;
    null for 2 x timestep, the stiffest MuJoCo allows.
    """
    solref_dampratio: bounded(0.0, 100.0) = 1.0
    """Contact damping ratio (1 = critical), at most 100."""
    kv: bounded(0.0, 1e5) = 50.0
    """Gain of the joint-velocity actuators, N m s/rad, at most 1e5 (a soft servo: a step of the command is a
    small torque impulse).
    """
    ctrl_limit: bounded(0.0, 1e3) = 40.0
    """Joint-rate command range +-, rad/s, at most 1e3."""
    force_limit: bounded(0.0, 1e6) = 300.0
    """Actuator torque range +-, N m, at most 1e6."""
    settle_s: bounded(0.0, 100.0, lo_open=False) = 1.0
    """Time on the wheels at zero command before t = 0, s, at most 100 (it counts towards the physics-step
    limit)."""
    slip_rate_hz: bounded(0.0, 1e5) | None = None
    """Rate of the slip log, Hz, at most 1e5; null for every physics step."""
    tilt_limit_rad: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = 0.5
    """A segment tilting more than this stops the run (``tipped_over``), rad."""
    slew_limit: bounded(0.0, 1e6) | None = None
    """Largest rate of change of the joint-rate command, rad/s^2 (a drive's acceleration limit); null for
    none.
    """
    hold_gain: Annotated[float, Field(ge=0.0, le=200.0)] = 20.0
    """Joint-angle hold around the velocity servos, 1/s: the command integrated into a reference angle, ``u +
    hold_gain (phi_ref - phi)`` sent (0: plain velocity servo).
    """

    #: Only the kinematic plant is the ODE a continuous-time run integrates.
    supports_continuous: ClassVar[bool] = False
    #: The plant keeps a slip log: its runs have ``metrics.slip``.
    keeps_slip_log: ClassVar[bool] = True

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

    def validation_problem(self, dt: float, duration: float, gamma: float, g0, phi0):
        """Why this plant cannot run a scenario, found before anything runs, or None.

        Bounds the physics steps (per control period and per run) and the slip log's memory,
        compiles the model, and lets the snake settle when that is cheap (at most
        :data:`MAX_VALIDATION_SETTLE_STEPS` steps, about 0.1 s), so that settings MuJoCo rejects
        or that make the snake fall over at rest are refused as bad input.

        Parameters
        ----------
        dt : float
            Control period, s (already a whole number of timesteps).
        duration : float
            Simulated time of the run, s.
        gamma : float
            gamma*, rad.
        g0, phi0 : array_like
            The initial pose (m, m, rad) and shape (rad).

        Returns
        -------
        tuple (key, problem, fix) or None
            ``key`` relative to ``plant`` (None: the plant as a whole).
        """
        per_period = physics_substeps(dt, self.timestep)
        if per_period > MAX_SUBSTEPS:
            return (
                "timestep",
                f"a control period of {dt:g} s is {per_period} physics timesteps of {self.timestep:g} s, "
                f"more than the {MAX_SUBSTEPS:.0e} a control step may take",
                "raise plant.timestep or control_rate_hz.",
            )
        total = (self.settle_s + duration) / self.timestep
        if total > MAX_PHYSICS_STEPS:
            return (
                "timestep",
                f"(settle_s + duration) / timestep = {total:.3g} physics steps is more than the "
                f"{MAX_PHYSICS_STEPS:.0e} a run may take (about 10 min of MuJoCo)",
                "raise plant.timestep, or shorten duration or plant.settle_s.",
            )
        if self.slip_rate_hz is not None and self.slip_rate_hz * self.timestep > 1.0 + 1e-9:
            return (
                "slip_rate_hz",
                f"{self.slip_rate_hz:g} Hz is above the physics rate 1 / timestep = "
                f"{1.0 / self.timestep:g} Hz",
                f"set plant.slip_rate_hz <= {1.0 / self.timestep:g}, or null for every physics step.",
            )
        from snakectl.plants.base import PlantError
        from snakectl.plants.mujoco.plant import MujocoPlant

        try:
            plant = MujocoPlant(self, gamma)
        except ValueError as exc:  # MuJoCo's compiler: name the setting behind the element
            text = " ".join(str(exc).split())
            return _compile_key(text), f"MuJoCo does not compile the model ({text})", _COMPILE_FIX
        stride = plant.log_stride
        rows = total / stride
        nbytes = rows * plant.layout.width * 8.0
        if nbytes > MAX_SLIP_LOG_BYTES:
            return (
                "slip_rate_hz",
                f"the slip log would hold {rows:.3g} rows of {plant.layout.width} numbers "
                f"({nbytes / 2**30:.3g} GiB), more than the {MAX_SLIP_LOG_BYTES / 2**30:g} GiB allowed",
                "set plant.slip_rate_hz (e.g. 100) or shorten the run.",
            )
        if self.settle_s / self.timestep <= MAX_VALIDATION_SETTLE_STEPS:
            try:
                plant.reset(g0, phi0)
            except PlantError as exc:
                return (
                    None,
                    f"the snake does not settle on its wheels in settle_s = {self.settle_s:g} s ({exc})",
                    "keep the masses, friction, wheel radius, contact settings and timestep near their "
                    "defaults (README, 'MuJoCo contact physics').",
                )
        return None

    def control_period_problem(self, dt: float) -> str | None:
        """Why a control period dt (s) cannot drive this plant, or None if it can."""
        try:
            physics_substeps(dt, self.timestep)
        except ValueError as exc:
            return str(exc)
        return None


#: Most physics steps one control period may take: beyond it a control step stalls the loop
#: (1e5 steps of about 10 us each is a second per control step).
MAX_SUBSTEPS = 100_000
#: Most physics steps a run may take, settling included (about 10 min at 12.5 us a step; the
#: slowed paper scenario takes 1.9e6).
MAX_PHYSICS_STEPS = 5e7
#: Largest slip log a run may keep in memory, bytes.
MAX_SLIP_LOG_BYTES = 2.0 * 2**30
#: Validation lets the snake settle when it takes at most this many physics steps (~0.1 s).
MAX_VALIDATION_SETTLE_STEPS = 20_000

_COMPILE_FIX = (
    "raise plant.segment_mass, plant.wheel_mass, plant.wheel_radius or plant.link_length towards their "
    "defaults (MuJoCo refuses bodies with a mass or an inertia below 1e-15 and segments of no length)."
)


def _compile_key(text: str) -> str | None:
    """The plant key most likely behind a MuJoCo compile error, from the element it names."""
    if "fromto" in text:
        return "link_length"
    if "mass and inertia" in text:
        return "wheel_mass" if "'wheel_" in text else "segment_mass"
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


__all__ = [
    "LINK_RADIUS",
    "MAX_PHYSICS_STEPS",
    "MAX_SLIP_LOG_BYTES",
    "MAX_SUBSTEPS",
    "MAX_VALIDATION_SETTLE_STEPS",
    "WHEEL_WIDTH",
    "MujocoPlantSpec",
    "physics_substeps",
]
