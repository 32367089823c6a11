"""What lies between the plant and the controller: sensors that err, links that delay, actuators
that saturate, and a controller whose model of the snake is wrong.

The scenario's ``perturbations:`` block (:class:`PerturbationSpec`) holds these, and the
physical ones (:class:`~snakectl.plants.physical.PhysicalPerturbations`) that a contact-physics
plant builds into its model. Every measurement and every command of a zero-order-hold loop
passes through a :class:`Channel`: compiled stages (:data:`snakectl.control.loop.STAGE`) that
the control instant runs (:mod:`snakectl.sim.instant`), so both plants, the compiled loops and
the Python one, an environment and the governor all get the same perturbations. Each key of the
block is a perturbation term (:mod:`snakectl.sim.terms`): its spec and the stages it adds.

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
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from snakectl.control.loop import N_SLOTS, STAGE, identity_stage
from snakectl.core import registry
from snakectl.core.rng import stream
from snakectl.core.spec import Spec, Vec2, bounded
from snakectl.lie.jit import jit_signature
from snakectl.plants.base import M_PHI, STATE_SIZE
from snakectl.plants.physical import FloorSpec, PayloadSpec, PhysicalPerturbations, PushSpec
from snakectl.sim.instant import run_side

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
        drawn = any(getattr(value, "draws_from_seed", lambda: False)() for _, value in self.terms())
        return drawn or bool(np.any(self.sensor_noise.std.vector())) or self.physical().draws_from_seed()

    def terms(self) -> list[tuple[str, object]]:
        """The registered perturbation terms that are set in this block: (name, spec) pairs."""
        out = []
        for entry in registry.components("perturbation"):
            value = getattr(self, entry.type, None)
            if value is not None:
                out.append((entry.type, value))
        return out

    def channel_is_null(self) -> bool:
        """Whether sensing, delays and actuator rate limits are all the identity (and no
        perturbation term of a plugin is set)."""
        n, a = self.sensor_noise, self.actuator
        return not self.terms() and (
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


# -- the built-in stages ----------------------------------------------------------------------


@jit_signature(STAGE)
def sensor_stage(k, params, state, draws, x):
    """``s = m + b + sigma n`` (n: the instant's draws, none when noiseless), then the joint
    angles rounded to multiples of the resolution. params: bias (7), std (7), resolution (0: none)."""
    for i in range(STATE_SIZE):
        x[i] = x[i] + params[i]
    if draws.size:
        for i in range(STATE_SIZE):
            x[i] += params[STATE_SIZE + i] * draws[i]
    q = params[2 * STATE_SIZE]
    if q > 0.0:
        for i in range(M_PHI, M_PHI + 2):
            x[i] = np.rint(x[i] / q) * q


@jit_signature(STAGE)
def delay_stage(k, params, state, draws, x):
    """An exact FIFO of d periods (state: d + 1 slots of x): x becomes the value it had d instants
    ago. params[0] = 1: before t = 0 it held the value at t = 0 (a measurement of the snake at
    rest); 0: it held zeros (no command was sent)."""
    n = x.size
    slots = state.size // n
    if k == 0 and params[0] != 0.0:
        for s in range(slots):
            state[s * n : (s + 1) * n] = x
    w = (k % slots) * n
    state[w : w + n] = x
    r = ((k + 1) % slots) * n
    x[:] = state[r : r + n]


@jit_signature(STAGE)
def limit_stage(k, params, state, draws, x):
    """Slew limit against the last applied rates (state), then saturation: params (largest change
    per period, rad/s; rate limit, rad/s), either inf for none."""
    step, rate = params[0], params[1]
    for i in range(2):
        v = x[i]
        up = state[i]
        if abs(v - up) > step:  # (within the limits the command passes exactly)
            v = up + math.copysign(step, v - up)
            while abs(v - up) > step:  # the sum's rounding: back off by ulps
                v = np.nextafter(v, up)
        state[i] = min(max(v, -rate), rate)
        x[i] = state[i]


@jit_signature(STAGE)
def saturate_stage(k, params, state, draws, x):
    """Saturation of each joint rate at params[0], rad/s (a rate limit without a slew limit)."""
    rate = params[0]
    for i in range(2):
        x[i] = min(max(x[i], -rate), rate)


@dataclass(frozen=True)
class Stage:
    """One compiled stage of the channel, as a perturbation term builds it.

    Attributes
    ----------
    side : {"sensing", "actuation"}
        On the measurement the controller reads (7 values, layout
        :data:`snakectl.plants.base.STATE`) or on the joint rates the actuators hold (2, rad/s).
    kernel : numba dispatcher
        Compiled for :data:`snakectl.control.loop.STAGE`: ``kernel(k, params, state, draws, x)``.
    params : ndarray
        Its constants.
    state : ndarray
        Its state at the start of a run (copied at every start); float64, may be empty.
    order : float
        Where it acts on its side: ascending (the built-in sensing stages sit at 10, the
        measurement delay at 90; on the actuation side the delay at 10, the limits at 90).
    draws : int
        Standard normal draws it takes per control instant, from the seed's stream ``stream``.
    stream : str
        The name of its random stream (:func:`snakectl.core.rng.stream`).
    """

    side: str
    kernel: object
    params: np.ndarray
    state: np.ndarray
    order: float = 50.0
    draws: int = 0
    stream: str = ""


def builtin_stages(spec: PerturbationSpec, dt: float) -> list[Stage]:
    """The stages of the built-in sensing, delay and actuator keys (none for identities)."""
    out = []
    n = spec.sensor_noise
    std, bias = n.std.vector(), n.bias.vector()
    if np.any(std) or np.any(bias) or n.phi_resolution is not None:
        q = 0.0 if n.phi_resolution is None else float(n.phi_resolution)
        params = np.concatenate([bias, std, [q]])
        draws = STATE_SIZE if np.any(std) else 0
        out.append(Stage("sensing", sensor_stage, params, np.empty(0), 10.0, draws, "sensor_noise"))
    dm = delay_periods(spec.delay.measurement_s, dt)
    da = delay_periods(spec.delay.actuation_s, dt)
    if dm is None or da is None:
        raise ValueError("delays must be whole numbers of control periods")
    if dm:
        out.append(Stage("sensing", delay_stage, np.ones(1), np.zeros((dm + 1) * STATE_SIZE), 90.0))
    if da:
        out.append(Stage("actuation", delay_stage, np.zeros(1), np.zeros((da + 1) * 2), 10.0))
    a = spec.actuator
    if a.slew_limit_rad_s2 is None and a.rate_limit_rad_s is not None:
        # stateless: the numbers of limit_stage with no slew limit, and a stage a continuous loop takes
        out.append(
            Stage("actuation", saturate_stage, np.array([float(a.rate_limit_rad_s)]), np.empty(0), 90.0)
        )
    elif a.slew_limit_rad_s2 is not None:
        rate = math.inf if a.rate_limit_rad_s is None else float(a.rate_limit_rad_s)
        step = math.inf if a.slew_limit_rad_s2 is None else _step_limit(a.slew_limit_rad_s2, dt)
        out.append(Stage("actuation", limit_stage, np.array([step, rate]), np.zeros(2), 90.0))
    return out


_NO_DRAWS = np.empty((0, 0))
_EMPTY = np.empty(0)


class _Side:
    """The stages of one side, their states and random streams during a run."""

    def __init__(self, stages: list[Stage], seed: int):
        if len(stages) > N_SLOTS:
            raise ValueError(f"at most {N_SLOTS} channel stages a side; this scenario has {len(stages)}")
        self.stages = sorted(stages, key=lambda s: s.order)
        self.seed = int(seed)
        self.start()

    def start(self) -> None:
        self.states = [np.array(s.state, dtype=float) for s in self.stages]
        self._rngs = [stream(self.seed, s.stream) if s.draws else None for s in self.stages]
        self._drawn = [np.empty((0, s.draws)) for s in self.stages]  # rows of the instants from _from
        self._from = 0

    def draws(self, k0: int, m: int) -> list[np.ndarray]:
        """Each stage's draws of the instants k0 .. k0 + m - 1 (drawn in instant order, once)."""
        out = []
        for i, (s, rng) in enumerate(zip(self.stages, self._rngs, strict=True)):
            if rng is None:
                out.append(np.empty((m, 0)))
                continue
            have = self._drawn[i]
            lo = k0 - self._from  # rows of `have` before k0 are not wanted any more
            keep = have[max(0, lo) :]
            need = k0 + m - (self._from + have.shape[0])
            if need > 0:
                keep = np.concatenate([keep, rng.standard_normal((need, s.draws))])
            out.append(np.ascontiguousarray(keep[:m]))
            self._drawn[i] = keep
        self._from = k0
        return out

    def record(self, draws: list[np.ndarray], states=None) -> tuple:
        """The ``SIDE`` record (:mod:`snakectl.control.loop`) with these draws."""
        n = len(self.stages)
        states = self.states if states is None else states
        pad = N_SLOTS - n
        return (
            n,
            tuple(s.kernel for s in self.stages) + (identity_stage,) * pad,
            tuple(np.ascontiguousarray(s.params, dtype=float) for s in self.stages) + (_EMPTY,) * pad,
            tuple(states) + (_EMPTY,) * pad,
            tuple(draws) + (_NO_DRAWS,) * pad,
        )


class Channel:
    """The sensors, delays and actuators between the plant and the controller (module docstring).

    Parameters
    ----------
    spec : PerturbationSpec
    dt : float
        Control period, s.
    seed : int
        The scenario's seed (each stage's random stream).
    stages : list of Stage, optional
        Further stages (perturbation terms of plugins); the built-in keys' are made from ``spec``.

    Attributes
    ----------
    measurement_periods, actuation_periods : int
        The delays, control periods.
    """

    def __init__(self, spec: PerturbationSpec, dt: float, seed: int, stages: list[Stage] | None = None):
        every = builtin_stages(spec, dt) + list(stages or [])
        for name, value in spec.terms():
            every += list(registry.get("perturbation", name).factory(value, dt))
        self.measurement_periods = delay_periods(spec.delay.measurement_s, dt)
        self.actuation_periods = delay_periods(spec.delay.actuation_s, dt)
        self.sensing = _Side([s for s in every if s.side == "sensing"], seed)
        self.actuation = _Side([s for s in every if s.side == "actuation"], seed)
        self._k = 0
        self._chunk = None  # (k0, m, sensing record, actuation record)

    def start(self, true0: np.ndarray) -> np.ndarray:
        """Start a run: the stages' states and streams anew. Returns what the sensors read at
        t = 0 (the controller's reset reads it), without moving any stage's state: the run's
        instant 0 senses it again, from the same draws."""
        self.sensing.start()
        self.actuation.start()
        self._k = 0
        self._chunk = None
        draws = self.sensing.draws(0, 1)
        copies = [s.copy() for s in self.sensing.states]
        seen = np.array(true0, dtype=float)
        run_side(self.sensing.record(draws, copies), 0, 0, seen)
        return seen

    def records(self, k0: int, m: int) -> tuple:
        """The ``CHANNEL`` record of the instants k0 .. k0 + m - 1 (:mod:`snakectl.control.loop`)."""
        rec = (
            self.sensing.record(self.sensing.draws(k0, m)),
            self.actuation.record(self.actuation.draws(k0, m)),
        )
        self._chunk = (k0, m, *rec)
        return rec

    def _records_for(self, k: int) -> tuple[int, tuple, tuple]:
        c = self._chunk
        if c is None or not c[0] <= k < c[0] + c[1]:
            self.records(k, _PY_CHUNK)
            c = self._chunk
        return k - c[0], c[2], c[3]

    def measure(self, true: np.ndarray, out: np.ndarray) -> None:
        """The measurement the controller reads at the next instant, written into ``out``, for
        the instant's true measurement ``true`` (instants counted from :meth:`start`)."""
        j, sensing, _ = self._records_for(self._k)
        out[:] = true
        run_side(sensing, self._k, j, out)

    def actuate(self, command: np.ndarray, out: np.ndarray) -> None:
        """The joint rates the actuators apply at this instant (rad/s), written into ``out``, for
        the controller's ``command`` of this instant; the instant ends here."""
        j, _, actuation = self._records_for(self._k)
        out[:] = command
        run_side(actuation, self._k, j, out)
        self._k += 1


#: Instants per block of draws for a caller that goes instant by instant (:meth:`Channel.measure`).
_PY_CHUNK = 4096


__all__ = [
    "ActuatorSpec",
    "Channel",
    "DelaySpec",
    "ModelMismatchSpec",
    "NoiseBiasSpec",
    "NoiseStdSpec",
    "PerturbationSpec",
    "SensorNoiseSpec",
    "Stage",
    "builtin_stages",
    "delay_periods",
]
