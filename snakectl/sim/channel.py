"""What lies between the plant and the controller: sensors that err, links that delay, actuators
that saturate, and a controller whose model of the snake is wrong.

The scenario's ``perturbations:`` block (:class:`PerturbationSpec`) holds these, and the
MuJoCo-only ones (:class:`~snakectl.plants.mujoco.perturbations.PhysicalPerturbations`) that
the MuJoCo plant builds into its model. The zero-order-hold loop passes every measurement and
every command through a :class:`Channel`; both plants therefore get the same perturbations.

At control instant k, with true measurement ``m_k`` and controller output ``c_k``:

* sensing: ``s_k = m_k + b + sigma n_k`` (n_k standard normal, drawn from the scenario's seed,
  one stream for the sensors), then the joint angles quantised to ``phi_resolution``;
* measurement delay of d_m periods: the controller sees ``s_{k - d_m}`` (``s_0`` before t = 0,
  where the snake rested);
* actuation delay of d_a periods: ``c_{k - d_a}`` reaches the actuators (zero before t = 0);
* actuators: the delayed command is slew limited against the previous applied command
  (``|u_k - u_{k-1}| <= slew dt``), then saturated (``|u_k| <= rate limit``), in that order, so
  that both limits hold at every instant; ``u_k`` is held over ``[t_k, t_k + dt)``.

Each delay is an exact FIFO of whole control periods: the scenario refuses a delay that is not
a whole number of them.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from snakectl.core.rng import stream
from snakectl.core.spec import Spec, Vec2, bounded
from snakectl.plants.base import M_PHI, STATE_SIZE
from snakectl.plants.mujoco.perturbations import FloorSpec, PayloadSpec, PhysicalPerturbations, PushSpec

_NonNeg = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
#: A joint quantity: one value for both joints, or one per joint.
_PerJointNonNeg = _NonNeg | Annotated[list[_NonNeg], Field(min_length=2, max_length=2)]
_Signed = Annotated[float, Field(ge=-1e3, le=1e3, allow_inf_nan=False)]
_PerJointSigned = _Signed | Annotated[list[_Signed], Field(min_length=2, max_length=2)]


def _pair(v) -> list[float]:
    return [float(v), float(v)] if isinstance(v, int | float) else [float(x) for x in v]


class NoiseStdSpec(Spec):
    """Standard deviations of the Gaussian sensor noise, per measured quantity."""

    x: _NonNeg = 0.0
    """Of the measured x of R_c, m."""
    y: _NonNeg = 0.0
    """Of the measured y of R_c, m."""
    theta: _NonNeg = 0.0
    """Of the measured heading theta, rad."""
    phi: _PerJointNonNeg = 0.0
    """Of the measured joint angles, rad (one value, or ``[phi1, phi2]``)."""
    phi_dot: _PerJointNonNeg = 0.0
    """Of the measured joint rates, rad/s (one value, or ``[phi1_dot, phi2_dot]``)."""

    def vector(self) -> np.ndarray:
        """In the measurement's layout (x, y, theta, phi1, phi2, phi1_dot, phi2_dot)."""
        return np.array([self.x, self.y, self.theta, *_pair(self.phi), *_pair(self.phi_dot)])


class NoiseBiasSpec(Spec):
    """Constant offsets of the sensors, per measured quantity."""

    x: _Signed = 0.0
    """Of the measured x, m."""
    y: _Signed = 0.0
    """Of the measured y, m."""
    theta: _Signed = 0.0
    """Of the measured theta, rad."""
    phi: _PerJointSigned = 0.0
    """Of the measured joint angles, rad (one value, or ``[phi1, phi2]``)."""
    phi_dot: _PerJointSigned = 0.0
    """Of the measured joint rates, rad/s."""

    def vector(self) -> np.ndarray:
        """In the measurement's layout."""
        return np.array([self.x, self.y, self.theta, *_pair(self.phi), *_pair(self.phi_dot)])


class SensorNoiseSpec(Spec):
    """Errors of the measurements the controller reads."""

    std: NoiseStdSpec = NoiseStdSpec()
    """Gaussian noise, drawn anew at every control instant from the scenario's seed."""
    bias: NoiseBiasSpec = NoiseBiasSpec()
    """Constant offsets."""
    phi_resolution: bounded(0.0, 1.0) | None = None
    """Encoder resolution, rad: the measured joint angles are rounded to multiples of it (after noise and
    bias); null: not quantised.
    """


class DelaySpec(Spec):
    """Transport delays, each a whole number of control periods."""

    measurement_s: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 0.0
    """Age of the measurement the controller reads, s (0 <= d <= 10, a whole number of control periods)."""
    actuation_s: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 0.0
    """Time a command takes to reach the actuators, s (a whole number of control periods)."""


class ActuatorSpec(Spec):
    """Limits of the joint actuators on the commands they apply."""

    rate_limit_rad_s: bounded(0.0, 1e3) | None = None
    """Saturation of each applied joint rate: ``|u| <= limit``, rad/s; null: none."""
    slew_limit_rad_s2: bounded(0.0, 1e6) | None = None
    """Largest change of an applied joint rate per second, rad/s^2 (per period: limit x dt); null: none."""
    torque_limit_nm: bounded(0.0, 1e6) | None = None
    """MuJoCo only: largest torque of each joint servo, N m (replaces ``plant.force_limit``)."""


class ModelMismatchSpec(Spec):
    """The snake the controller believes it drives, where it differs from the plant."""

    link_length: bounded(0.0, 100.0) | None = None
    """Link length L the controller's kinematics use, m; null: the plant's (``plant.link_length``)."""
    gamma: Annotated[float, Field(gt=0.0, lt=math.pi / 2, allow_inf_nan=False)] | None = None
    """gamma* the controller's model uses (its law and its reference shape eta_r), rad; null:
    ``controller.gamma``, which also places R_c on the plant.
    """


class PerturbationSpec(Spec):
    """Everything a real snake meets that the nominal closed loop does not: the ``perturbations:``
    block of a scenario. Every random element is drawn from the scenario's ``seed``."""

    sensor_noise: SensorNoiseSpec = SensorNoiseSpec()
    """Noise, bias and quantisation of the measurements."""
    delay: DelaySpec = DelaySpec()
    """Measurement and actuation delays."""
    actuator: ActuatorSpec = ActuatorSpec()
    """Rate, slew and torque limits."""
    model_mismatch: ModelMismatchSpec = ModelMismatchSpec()
    """The geometry the controller believes."""
    wheel_friction: Vec2 | None = None
    """MuJoCo only: range ``[lo, hi]`` from which each wheel's sliding friction is drawn (0 < lo <= hi <=
    100); null: ``plant.friction`` for every wheel.
    """
    payload: list[PayloadSpec] = []
    """MuJoCo only: masses fixed to segments."""
    floor: FloorSpec | None = None
    """MuJoCo only: a sloped or rough floor."""
    pushes: list[PushSpec] = []
    """MuJoCo only: force impulses on segments."""

    @model_validator(mode="after")
    def _physical_valid(self):
        self.physical()  # the MuJoCo part's own checks (e.g. the friction range's order)
        return self

    def physical(self) -> PhysicalPerturbations:
        """The MuJoCo-only part, as the MuJoCo plant takes it."""
        return PhysicalPerturbations(
            wheel_friction=self.wheel_friction,
            payload=self.payload,
            floor=self.floor,
            pushes=self.pushes,
            torque_limit_nm=self.actuator.torque_limit_nm,
        )

    def physical_keys(self) -> list[str]:
        """The MuJoCo-only keys that are set (for a plant that cannot apply them)."""
        p = self.physical()
        out = []
        if p.wheel_friction is not None:
            out.append("wheel_friction")
        if p.payload:
            out.append("payload")
        if p.floor is not None and not (p.floor.slope_deg == 0.0 and p.floor.roughness is None):
            out.append("floor")
        if p.pushes:
            out.append("pushes")
        if p.torque_limit_nm is not None:
            out.append("actuator.torque_limit_nm")
        return out

    def draws_from_seed(self) -> bool:
        """Whether any part of the block is random (two seeds give two different runs)."""
        return bool(np.any(self.sensor_noise.std.vector())) or self.physical().draws_from_seed()

    def channel_is_null(self) -> bool:
        """Whether sensing, delays and actuator rate limits are all the identity."""
        n, a = self.sensor_noise, self.actuator
        return (
            not np.any(n.std.vector())
            and not np.any(n.bias.vector())
            and n.phi_resolution is None
            and self.delay.measurement_s == 0.0
            and self.delay.actuation_s == 0.0
            and a.rate_limit_rad_s is None
            and a.slew_limit_rad_s2 is None
        )


def _step_limit(slew: float, dt: float) -> float:
    """The largest change per period, rad/s, of a slew limit (rad/s^2) over a period dt (s), rounded
    down so that a change of at most it, divided by dt, never reads above the limit."""
    step = float(slew) * dt
    while step / dt > slew:
        step = math.nextafter(step, 0.0)
    return step


def delay_periods(delay_s: float, dt: float) -> int | None:
    """A delay as a whole number of control periods, or None if it is not one (to 1e-9)."""
    k = round(delay_s / dt)
    return k if abs(k * dt - delay_s) <= 1e-9 * max(1.0, delay_s) else None


class Channel:
    """The sensors, delays and actuators between the plant and the controller (module docstring).

    Parameters
    ----------
    spec : PerturbationSpec
    dt : float
        Control period, s.
    seed : int
        The scenario's seed (the sensor noise's stream).

    Attributes
    ----------
    measurement_periods, actuation_periods : int
        The delays, control periods.
    """

    def __init__(self, spec: PerturbationSpec, dt: float, seed: int):
        noise = spec.sensor_noise
        self.std = noise.std.vector()
        self.bias = noise.bias.vector()
        self.resolution = noise.phi_resolution
        self._noisy = bool(np.any(self.std))
        dm = delay_periods(spec.delay.measurement_s, dt)
        da = delay_periods(spec.delay.actuation_s, dt)
        if dm is None or da is None:
            raise ValueError("delays must be whole numbers of control periods")
        self.measurement_periods, self.actuation_periods = dm, da
        a = spec.actuator
        self.rate_limit = math.inf if a.rate_limit_rad_s is None else float(a.rate_limit_rad_s)
        self.step_limit = math.inf if a.slew_limit_rad_s2 is None else _step_limit(a.slew_limit_rad_s2, dt)
        self._rng = stream(seed, "sensor_noise")
        self._sensed: deque[np.ndarray] = deque()
        self._commands: deque[np.ndarray] = deque()
        self._applied = np.zeros(2)
        self._seen = np.empty(STATE_SIZE)

    def _sense(self, true: np.ndarray) -> np.ndarray:
        s = true + self.bias
        if self._noisy:
            s += self.std * self._rng.standard_normal(STATE_SIZE)
        if self.resolution is not None:
            q = self.resolution
            s[M_PHI : M_PHI + 2] = np.round(s[M_PHI : M_PHI + 2] / q) * q
        return s

    def start(self, true0: np.ndarray) -> np.ndarray:
        """Sense the state at t = 0 (the controller's reset reads it); fill the FIFOs with what
        they held at rest before t = 0. Returns the measurement the controller sees at t = 0."""
        s0 = self._sense(np.asarray(true0, float))
        self._sensed = deque([s0] * (self.measurement_periods + 1), maxlen=self.measurement_periods + 1)
        self._commands = deque([np.zeros(2)] * self.actuation_periods, maxlen=self.actuation_periods + 1)
        self._applied = np.zeros(2)
        self._started = False
        return s0.copy()

    def measure(self, true: np.ndarray, out: np.ndarray) -> None:
        """The measurement the controller reads at this instant, written into ``out``; the
        instant's true measurement ``true`` enters the FIFO (the first call is t = 0's, already
        sensed by :meth:`start`)."""
        if self._started:
            self._sensed.append(self._sense(true))
        self._started = True
        out[:] = self._sensed[0]

    def actuate(self, command: np.ndarray, out: np.ndarray) -> None:
        """The joint rates the actuators apply at this instant (rad/s), written into ``out``, for
        the controller's ``command`` of this instant."""
        self._commands.append(np.array(command, dtype=float))
        c = self._commands.popleft()
        u = self._applied
        for i in range(2):
            v = c[i]
            if abs(v - u[i]) > self.step_limit:  # (within the limits the command passes exactly)
                v = u[i] + math.copysign(self.step_limit, v - u[i])
                while abs(v - u[i]) > self.step_limit:  # the sum's rounding: back off by ulps
                    v = math.nextafter(v, u[i])
            u[i] = min(max(v, -self.rate_limit), self.rate_limit)
        out[:] = u


__all__ = [
    "ActuatorSpec",
    "Channel",
    "DelaySpec",
    "ModelMismatchSpec",
    "NoiseBiasSpec",
    "NoiseStdSpec",
    "PerturbationSpec",
    "SensorNoiseSpec",
    "delay_periods",
]
