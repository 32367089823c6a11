"""The tracking task: follow a scenario's reference with the two joint rates.

One episode is one run of the scenario: it starts from the scenario's initial state, settled on
the wheels, and lasts its duration (``n_steps - 1`` actions: the run's last instant is observed
but holds no command, as in snakectl's loops). The reference is sampled on the control instants
exactly as the native loop samples it, per-row slow-downs included.

Observations (float64 arrays)
    ``pose_error`` (3: m, m, rad): the pose of R_c in the reference frame, ``g_r^-1 g`` (its
    heading wrapped to (-pi, pi]); ``phi`` (2, rad) and ``phi_dot`` (2, rad/s); ``v_r`` (3: m/s,
    m/s, rad/s), the reference body velocity; ``eta_r`` (2, dimensionless) and ``eta_r_dot``
    (2, 1/s), the reference shape variables and their rates; and the joint servos' command
    filter, without which the state is not Markov: ``command_applied`` (2, rad/s), the last
    command after the slew limit, and ``hold_error`` (2, rad), the joint-angle hold's reference
    minus phi (the servo's ctrl is ``command_applied + hold_gain hold_error``).

Reward (in [0, 1])
    ``tolerance(e_p) (1 + tolerance(|e_theta|)) / 2`` from ``dm_control.utils.rewards.tolerance``
    with gaussian sigmoids: 1 within :data:`POSITION_BOUND_M` of the reference position,
    :data:`VALUE_AT_MARGIN` at :data:`POSITION_MARGIN_M` beyond it; the heading likewise
    (:data:`HEADING_BOUND_RAD`, :data:`HEADING_MARGIN_RAD`). The TF law stabilises practically:
    its error stays of the size of its transverse function (tenths of a metre on the paper's
    path), never zero, so the bounds are of that order.

Actions
    The two joint-rate commands, rad/s, shape (2,); the spec's bounds are the actuators' control
    range. An action is not clipped: it enters the plant's command filter as the native loop's
    command does, and MuJoCo holds the actuators' ctrl within the range. A non-finite action ends
    the episode (discount 0), as a non-finite command stops a native run.

Termination
    Discount 0 when the snake tips over (a segment tilts past the plant's ``tilt_limit_rad``),
    the physics fails or MuJoCo warns, an action is not finite, or the shape comes within
    ``stop.singular_margin`` of a singular one; discount 1 (a truncation) at the reference's end.

Perturbations
    Every ``perturbations:`` entry of the scenario acts as in a native run: the observations are
    what the sensors read (noise, bias, quantisation, a measurement delay: the channel's sensing
    stages, :mod:`snakectl.sim.channel`), an action passes the actuation stages (a delay, rate and
    slew limits) before the servos hold it, and the physical ones (per-wheel friction, payloads,
    a floor, pushes, a torque limit) are in the model. The reward and the termination read the
    true state. Each episode draws a new realisation of the random ones (sensor noise, wheel
    frictions, a rough floor's heights) from its own seed: :attr:`Tracking.next_episode_seed` if
    set (Gymnasium's ``reset(seed=...)`` sets it), else one drawn from the task's random state
    (seeded with the scenario's ``seed`` unless ``random`` is given), so domain randomisation is
    a scenario file. An episode of seed s under the TF policy is the native run of the scenario
    with ``seed: s``, number for number.
"""

from __future__ import annotations

import math

import numpy as np
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from snakectl.control.base import Observation
from snakectl.core.stop import StopReason
from snakectl.kinematics.snake import near_singular
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, PlantError
from snakectl.reference.table import ReferenceSamples
from snakectl.sim.zoh import reference_chunk

#: Position error within which the reward's position factor is 1, m.
POSITION_BOUND_M = 0.1
#: Position error beyond the bound at which that factor has fallen to :data:`VALUE_AT_MARGIN`, m.
POSITION_MARGIN_M = 1.0
#: Heading error within which the heading factor is 1, rad.
HEADING_BOUND_RAD = 0.1
#: Heading error beyond the bound at which that factor has fallen to :data:`VALUE_AT_MARGIN`, rad.
HEADING_MARGIN_RAD = math.pi / 2
#: The value of a factor at its margin.
VALUE_AT_MARGIN = 0.1

#: The observations, in order, with their sizes and units.
OBSERVATIONS = (
    ("pose_error", 3, "m, m, rad"),
    ("phi", 2, "rad"),
    ("phi_dot", 2, "rad/s"),
    ("v_r", 3, "m/s, m/s, rad/s"),
    ("eta_r", 2, "1"),
    ("eta_r_dot", 2, "1/s"),
    ("command_applied", 2, "rad/s"),
    ("hold_error", 2, "rad"),
)


def pose_error(g, g_r) -> np.ndarray:
    """``g_r^-1 g`` on SE(2): the pose g (m, m, rad) in the frame of g_r, heading wrapped."""
    c, s = math.cos(g_r[2]), math.sin(g_r[2])
    dx, dy = g[0] - g_r[0], g[1] - g_r[1]
    dth = math.remainder(g[2] - g_r[2], 2.0 * math.pi)
    return np.array([c * dx + s * dy, -s * dx + c * dy, dth])


class Tracking(base.Task):
    """Track a scenario's reference (see the module's documentation).

    Parameters
    ----------
    scenario : Scenario
        A validated MuJoCo scenario (:func:`snakectl.envs.load` checks it).
    random : int or numpy.random.RandomState, optional
        Where the episodes' seeds are drawn from (default: the scenario's ``seed``).

    Attributes
    ----------
    scenario : Scenario
    reference : Reference or ClockedReference
        The reference on the run's clock.
    n_steps : int
        Control instants of an episode (actions: ``n_steps - 1``).
    instant : int
        The current control instant k (t = k dt).
    episode : int
        Episodes started so far.
    next_episode_seed : int or None
        The seed of the next episode's perturbations, used once (None: drawn).
    episode_seed : int or None
        The seed of the current episode.
    channel : Channel or None
        The current episode's perturbation channel (None: the identity).
    """

    def __init__(self, scenario, random=None):
        super().__init__(random=scenario.spec.seed if random is None else random)
        self.next_episode_seed: int | None = None
        self.episode_seed: int | None = None
        self.channel = None
        self._sensed = None  # ((episode, instant), what the sensors read then)
        self.scenario = scenario
        self.reference = scenario.reference()
        self.n_steps = scenario.n_steps
        self.dt = scenario.dt
        self.margin = scenario.spec.stop.singular_margin
        self.instant = 0
        self.episode = 0
        self._stream = None
        self._chunk: ReferenceSamples | None = None
        self._k0 = 0
        self._cached = None
        self._cached_seen = None
        self.applied = np.zeros(2)

    # -- the reference on the control instants ------------------------------------------------
    def samples(self) -> tuple[ReferenceSamples, int]:
        """The reference chunk holding the current instant and the instant's index in it: the
        chunks of :func:`snakectl.sim.zoh.run_zoh`, sampled as it samples them
        (:func:`~snakectl.sim.zoh.reference_chunk`)."""
        if self._stream is None:
            raise RuntimeError("the environment has not been reset yet: call its reset() first")
        k = self.instant
        if self._chunk is None or not self._k0 <= k < self._k0 + self._chunk.t.size:
            self._k0, self._chunk = reference_chunk(self._stream, k, self.n_steps, self.dt)
        return self._chunk, k - self._k0

    def measured(self, physics) -> np.ndarray:
        """What the sensors read at the current instant (the true measurement through the
        channel's sensing stages, once per instant); the true measurement without a channel."""
        m = physics.measurement()
        if self.channel is None:
            return m
        key = (self.episode, self.instant)
        if self._sensed is None or self._sensed[0] != key:
            seen = np.empty_like(m)
            self.channel.measure(m, seen)
            self._sensed = (key, seen)
        return self._sensed[1]

    def actuate(self, action) -> np.ndarray:
        """The joint rates (rad/s) the actuators hold for the current instant's action: the
        action through the channel's actuation stages (itself without a channel)."""
        a = np.asarray(action, dtype=float)
        if self.channel is None:
            return a
        u = np.empty(2)
        self.channel.actuate(a, u)
        return u

    def observation_of(self, physics, true: bool = False) -> Observation:
        """What the native loop hands its controller at the current instant: the measurement
        (what the sensors read; ``true``: the true one) and the reference sample (the arrays are
        views, valid until the next step)."""
        ref, i = self.samples()
        m = physics.measurement() if true else self.measured(physics)
        return Observation(
            float(ref.t[i]),
            m[M_G : M_G + 3],
            m[M_PHI : M_PHI + 2],
            m[M_PHI_DOT : M_PHI_DOT + 2],
            ref.g_r[i],
            ref.v_r[i],
            ref.eta_r[i],
            ref.eta_r_dot[i],
        )

    def ratio(self) -> float | None:
        """The slow-down of the current instant relative to the first row's (the factor a
        controller's gains are divided by), or None on a uniform clock."""
        ref, i = self.samples()
        return None if ref.ratio is None else float(ref.ratio[i])

    # -- dm_control's hooks ---------------------------------------------------------------------
    def initialize_episode(self, physics):
        scen = self.scenario
        seed = self.next_episode_seed
        self.next_episode_seed = None
        self.episode_seed = int(self.random.randint(0, 2**31 - 1)) if seed is None else int(seed)
        if hasattr(physics.plant, "redraw"):
            physics.plant.redraw(self.episode_seed)
        physics.reset_snake(scen.spec.initial.g, scen.initial_phi())
        self.channel = scen.channel(seed=self.episode_seed)
        if self.channel is not None:
            self.channel.start(physics.measurement())
        self.instant = 0
        self.episode += 1
        self._stream = self.reference.stream()
        self._chunk = None
        self._cached = None
        self._cached_seen = None
        self._sensed = None
        super().initialize_episode(physics)

    def action_spec(self, physics):
        """The two joint-rate commands, rad/s, within the actuators' control range."""
        m = physics.model
        ids = physics.plant.index.phi_actuator
        lo = np.array([m.actuator_ctrlrange[a][0] for a in ids], dtype=float)
        hi = np.array([m.actuator_ctrlrange[a][1] for a in ids], dtype=float)
        return specs.BoundedArray((2,), np.float64, lo, hi, name="phi_dot_cmd")

    def observation_spec(self, physics):
        return {name: specs.Array((n,), np.float64, name=name) for name, n, _ in OBSERVATIONS}

    def before_step(self, action, physics):
        a = np.asarray(action, dtype=float)
        if a.shape != (2,):
            raise ValueError(
                f"an action is the two joint-rate commands, shape (2,), rad/s; got shape {a.shape}"
            )
        if not (math.isfinite(a[0]) and math.isfinite(a[1])):
            # as the native loop stops on a non-finite command: the episode ends, discount 0
            physics.failure = PlantError(
                StopReason.NON_FINITE,
                f"the policy returned a non-finite command {a.tolist()} "
                f"at t = {self.instant * self.dt:.4f} s",
            )
        # not clipped: the plant's command filter gets the command as the native loop gives it,
        # and MuJoCo holds the actuators' ctrl within their range
        self.applied = self.actuate(a)
        physics.set_command(self.applied)
        # the instant the step ends at (not in after_step: base.Task calls that at a reset too)
        self.instant += 1

    def _error(self, physics, true: bool = True) -> tuple[Observation, np.ndarray]:
        """The observation of the current instant (true, or as the sensors read it) and its pose
        error, computed once per instant."""
        key = (self.episode, self.instant, true)
        cache = self._cached if true else self._cached_seen
        if cache is None or cache[0] != key:
            obs = self.observation_of(physics, true=true)
            cache = (key, obs, pose_error(obs.g, obs.g_r))
            if true:
                self._cached = cache
            else:
                self._cached_seen = cache
        return cache[1], cache[2]

    def get_observation(self, physics):
        obs, e = self._error(physics, true=self.channel is None)
        applied, hold = physics.command_state()
        return {
            "pose_error": e.copy(),
            "phi": obs.phi.copy(),
            "phi_dot": obs.phi_dot.copy(),
            "v_r": np.array(obs.v_r, dtype=float),
            "eta_r": np.array(obs.eta_r, dtype=float),
            "eta_r_dot": np.array(obs.eta_r_dot, dtype=float),
            "command_applied": applied,
            "hold_error": hold - obs.phi,
        }

    def get_reward(self, physics):
        _, e = self._error(physics)
        ex, ey, eth = e.tolist()
        # both factors in one call of tolerance: outside its bounds tolerance is
        # sigmoid((x - bound) / margin), so each distance is shifted and scaled here
        d = np.array(
            (
                max(0.0, math.hypot(ex, ey) - POSITION_BOUND_M) / POSITION_MARGIN_M,
                max(0.0, abs(eth) - HEADING_BOUND_RAD) / HEADING_MARGIN_RAD,
            )
        )
        position, heading = rewards.tolerance(
            d, bounds=(0.0, 0.0), margin=1.0, sigmoid="gaussian", value_at_margin=VALUE_AT_MARGIN
        ).tolist()
        return position * (1.0 + heading) / 2.0

    def get_termination(self, physics):
        if physics.failure is not None:
            return 0.0
        phi = self._error(physics)[0].phi
        if near_singular(phi[0], phi[1], self.margin):
            return 0.0
        if self.instant >= self.n_steps - 1:
            return 1.0
        return None


__all__ = [
    "HEADING_BOUND_RAD",
    "HEADING_MARGIN_RAD",
    "OBSERVATIONS",
    "POSITION_BOUND_M",
    "POSITION_MARGIN_M",
    "VALUE_AT_MARGIN",
    "Tracking",
    "pose_error",
]
