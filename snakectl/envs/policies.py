"""Policies for the tracking environment: the TF law and a random baseline.

A policy is a callable of a dm_env ``TimeStep`` (or of a Gymnasium observation) returning an
action. Both here also have :attr:`Policy.signals` and :attr:`Policy.output`, the output vector
of their last call (command first, then diagnostics), which is what
:func:`snakectl.envs.record_episode` keeps: a recorded episode has the time series, metrics and
recording of a native run.
"""

from __future__ import annotations

import numpy as np

from snakectl.control.base import CMD, ControllerBase, Signals
from snakectl.sim.run import initial_observation


def dm_environment(env):
    """The dm_control environment of ``env``: itself, or the one a Gymnasium wrapper (shimmy's
    ``DmControlCompatibilityV0``, possibly inside Gymnasium's own wrappers) holds.

    Raises
    ------
    TypeError
        For anything else (a vector env, another environment).
    """
    inner = getattr(env, "unwrapped", env)
    inner = getattr(inner, "_env", inner)  # shimmy keeps the dm_control environment there
    if not hasattr(getattr(inner, "task", None), "observation_of"):
        raise TypeError(
            f"{type(env).__name__} is not a snakectl environment: give one made by snakectl.envs.load "
            "or gymnasium.make('snakectl/Tracking-v0') (one environment, not a vector of them)"
        )
    return inner


def is_gymnasium(env) -> bool:
    """Whether ``env`` is a Gymnasium environment (its policies take observations, not TimeSteps)."""
    return dm_environment(env) is not env


class Policy:
    """The base of the policies here: a callable with a signal layout and its last output.

    Attributes
    ----------
    name : str
    signals : Signals
        The layout of :attr:`output` (``phi_dot_cmd`` rad/s first).
    output : ndarray or None
        The output vector of the last call.
    initial : dict
        What it reported at the start of the episode.
    """

    name = "policy"
    signals = Signals.of_controller(())
    output: np.ndarray | None = None
    #: What the policy reported at the episode's start (TF: how alpha(0) was chosen).
    initial: dict = {}

    def __call__(self, time_step_or_observation) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def controller(self):
        """A controller object with this policy's name, signals and derived series, for the
        writers of a run folder (:func:`snakectl.io.run.timeseries`)."""
        c = ControllerBase()
        c.name, c.signals = self.name, self.signals
        return c

    def facts(self) -> dict:
        """What reproduces the policy, for the summary's ``episode`` block (e.g. a seed)."""
        return {}


class CallablePolicy(Policy):
    """Any callable of a ``TimeStep`` (dm_control) or of an observation (Gymnasium) returning
    the two joint rates (rad/s), as a :class:`Policy` (its output is the action).

    Parameters
    ----------
    fn : callable
    name : str, optional
        Default: the callable's ``__name__``.
    """

    def __init__(self, fn, name: str | None = None):
        self.fn = fn
        self.name = name or getattr(fn, "__name__", type(fn).__name__)

    def __call__(self, time_step_or_observation=None) -> np.ndarray:
        action = np.asarray(self.fn(time_step_or_observation), dtype=float)
        self.output = action.copy()
        return action


def as_policy(policy) -> Policy:
    """``policy`` itself if it is a :class:`Policy`, else a :class:`CallablePolicy` of it."""
    return policy if isinstance(policy, Policy) else CallablePolicy(policy)


def dm_spec_bounds(denv) -> tuple[np.ndarray, np.ndarray]:
    """The action bounds of a dm_control environment, rad/s."""
    spec = denv.action_spec()
    return np.asarray(spec.minimum, dtype=float), np.asarray(spec.maximum, dtype=float)


class TFPolicy(Policy):
    """The scenario's controller (the TF law of Theorem 1) as a policy.

    It is a privileged policy: state feedback on the measured pose and shape and the reference,
    ignoring its argument. At each call it reads
    the observation the native loop hands its controller (the environment's physics and task:
    :meth:`~snakectl.envs.task.Tracking.observation_of`), restarts the controller at the first
    instant of each episode as the native loop does (alpha(0) chosen on the settled state), sets
    its gains for the instant's slow-down, and returns the joint-rate command (rad/s). Its
    ``pose_error`` observation carries the same information in the reference frame; reading the
    measurement itself keeps the numbers of the native run to the last bit. A second call at the
    same instant returns the same command (the controller's state moves once per instant). It
    refuses an environment whose action space was rescaled (it returns rad/s) and a vector env.

    Parameters
    ----------
    env : dm_control Environment or Gymnasium env
        One made by :func:`snakectl.envs.load` (or ``gymnasium.make("snakectl/Tracking-v0")``).
    """

    name = "tf"

    def __init__(self, env):
        denv = dm_environment(env)
        space = getattr(env, "action_space", None)
        if space is not None and is_gymnasium(env):
            native = dm_spec_bounds(denv)
            if getattr(space, "shape", None) != (2,) or not (
                np.array_equal(space.low, native[0]) and np.array_equal(space.high, native[1])
            ):
                raise ValueError(
                    "the TF policy returns joint rates in rad/s: wrap the environment after it, "
                    "not before (its action space must be the environment's own, "
                    f"[{native[0].tolist()}, {native[1].tolist()}])"
                )
        self.task, self.physics = denv.task, denv.physics
        self.dt = denv.control_timestep()
        self._episode = None
        self._last = None
        self.ctrl = self.task.scenario.build_controller()
        self.signals = self.ctrl.signals

    def __call__(self, time_step_or_observation=None) -> np.ndarray:
        task = self.task
        key = (task.episode, task.instant)
        if key == self._last:  # a second call at the same instant: the controller moved on already
            return self.output[CMD : CMD + 2].copy()
        if self._episode != task.episode:
            if task.instant != 0 or task.episode == 0:
                raise RuntimeError(
                    "the TF policy starts at an episode's first instant: call the environment's "
                    "reset() and then the policy at every step"
                )
            self._start()
        ratio = task.ratio()
        if ratio is not None:
            self.ctrl.rescale_time(ratio)
        self.output = self.ctrl.command(task.observation_of(self.physics), self.dt)
        self._last = key
        return self.output[CMD : CMD + 2].copy()

    def _start(self) -> None:
        """Restart the controller on the episode's first observation, as the native loop does
        (what the sensors read at t = 0, through the episode's channel)."""
        task = self.task
        self.ctrl = task.scenario.build_controller()
        obs0, _ = initial_observation(self.physics.plant, task.reference)
        if task.channel is not None:
            seen = task.measured(self.physics)
            obs0 = obs0._replace(g=seen[0:3].copy(), phi=seen[3:5].copy(), phi_dot=seen[5:7].copy())
        self.initial = self.ctrl.reset(obs0)
        self._episode = task.episode

    def true_error(self) -> np.ndarray | None:
        """The tracking error z of the true state at the current instant, at the controller's
        state before its command (what a native perturbed run records as ``z``); None without one."""
        if self._episode != self.task.episode:
            self._start()
        if (self.task.episode, self.task.instant) == self._last:
            raise RuntimeError("true_error() is asked before the policy's call at an instant")
        return self.ctrl.error(self.task.observation_of(self.physics, true=True))

    def controller(self):
        return self.ctrl


class RandomPolicy(Policy):
    """Joint-rate commands drawn uniformly within a share of the action range, rad/s.

    Parameters
    ----------
    env : dm_control Environment or Gymnasium env
    seed : int
        Seed of the draws (numpy's ``default_rng``).
    scale : float
        Share of the action range drawn from, in (0, 1] (1: the whole actuator range).
    """

    name = "random"

    def __init__(self, env, seed: int = 0, scale: float = 1.0):
        if not 0.0 < scale <= 1.0:
            raise ValueError(f"scale must be in (0, 1], got {scale}")
        lo, hi = dm_spec_bounds(dm_environment(env))
        mid = (hi + lo) / 2.0
        half = scale * (hi - lo) / 2.0
        self.low, self.high = mid - half, mid + half
        self.seed, self.scale = int(seed), float(scale)
        self.rng = np.random.default_rng(seed)

    def facts(self) -> dict:
        return {"seed": self.seed, "scale": self.scale}

    def __call__(self, time_step_or_observation=None) -> np.ndarray:
        action = self.rng.uniform(self.low, self.high)
        self.output = action.copy()
        return action


def tf_policy(env) -> TFPolicy:
    """The TF law as a policy of ``env`` (:class:`TFPolicy`)."""
    return TFPolicy(env)


def random_policy(env, seed: int = 0, scale: float = 1.0) -> RandomPolicy:
    """A uniformly random policy of ``env`` (:class:`RandomPolicy`), the baseline."""
    return RandomPolicy(env, seed=seed, scale=scale)


__all__ = [
    "CallablePolicy",
    "Policy",
    "RandomPolicy",
    "TFPolicy",
    "as_policy",
    "dm_environment",
    "dm_spec_bounds",
    "is_gymnasium",
    "random_policy",
    "tf_policy",
]
