"""An environment episode as a snakectl run folder: :func:`record_episode`.

The episode runs inside :func:`snakectl.io.run.run_scenario` in place of the native loop, with
the same recorder, online metrics, slip validation, figures and Rerun recording: a policy's
episode and the TF law's native run are read with the same tools (``snakectl compare``, the
Rerun viewer). The summary's ``episode`` block names the policy and gives its return.
"""

from __future__ import annotations

import math
import time

import numpy as np

from snakectl.control.base import CMD
from snakectl.core import signals
from snakectl.core.stop import Stop
from snakectl.envs.policies import as_policy, dm_environment, is_gymnasium
from snakectl.io.run import RunOutcome, run_scenario
from snakectl.plants.base import M_G, M_PHI, STATE_SIZE
from snakectl.sim.record import drive_chunks
from snakectl.sim.result import RunResult
from snakectl.sim.stop import interrupted_stop, non_finite_stop, shape_stop


class EpisodeLoop:
    """One episode of ``env`` under ``policy``, with :func:`~snakectl.io.run.simulate_scenario`'s
    interface (what :func:`run_scenario` calls as its ``loop``).

    Parameters
    ----------
    env : dm_control Environment or Gymnasium env
        Made by :func:`snakectl.envs.load` (or ``gymnasium.make("snakectl/Tracking-v0")``).
    policy : Policy or callable
        A :class:`~snakectl.envs.policies.Policy`, or a callable of a ``TimeStep`` (of an
        observation, for a Gymnasium ``env``) returning the action.

    Attributes
    ----------
    facts : dict
        After the episode: ``policy``, ``return`` (the sum of the rewards), ``actions``.
    """

    def __init__(self, env, policy):
        self.env = dm_environment(env)
        # a Gymnasium policy takes the observation; the episode steps the dm_control environment
        # inside the wrapper, whose observation is the same dict of arrays
        self._observation_only = is_gymnasium(env)
        self.policy = as_policy(policy)
        self.facts: dict = {}

    def __call__(self, scen, progress=None, on_phase=None, record_stride=1, on_chunk=None):
        env, task = self.env, self.env.task
        if on_phase is not None:
            on_phase("settle")
        self._ts = env.reset()
        if on_phase is not None:
            on_phase("loop")
        n = task.n_steps
        meas = env.physics.measurement()
        initial = {"g0": meas[M_G : M_G + 3].tolist(), "phi0": meas[M_PHI : M_PHI + 2].tolist()}
        self._return, self._actions, self._every = 0.0, 0, max(1, n // 100)
        heard = len(signals.received())

        def prepare(k0, k1):
            cref, _ = task.samples()  # the chunk of instants from k0, as the native loop's
            return k0, cref

        def run(chunk):
            k0, cref = chunk
            m = cref.t.size
            state = np.full((m, STATE_SIZE), np.nan)
            ctrl = np.full((m, self.policy.signals.size), np.nan)
            tns = np.zeros(m, dtype=np.int64)
            pert = self._perturbed_buffers(m)
            self._i = 0
            try:
                done, why = self._chunk(cref, k0, n, state, ctrl, tns, progress, pert)
            except KeyboardInterrupt:  # Ctrl-C or SIGTERM: keep what was recorded, say where
                done, why = self._i, interrupted_stop(float(cref.t[self._i]))
            except Exception:
                if not signals.arrived_since(heard):
                    raise
                done, why = self._i, interrupted_stop(float(cref.t[self._i]))
            layout = self.policy.signals
            return (
                done,
                why,
                lambda wall: RunResult.from_buffers(
                    cref, state, ctrl, layout, tns, done, why, wall, perturbed=pert
                ),
            )

        try:
            result = drive_chunks(n, task.dt, prepare, run, record_stride, on_chunk)
        finally:
            self.facts = {
                "policy": self.policy.name,
                "seed": task.episode_seed,
                **self.policy.facts(),
                "return": self._return,
                "actions": self._actions,
            }
        return result, {**initial, **self.policy.initial}, env.physics.plant, self.policy.controller()

    def _perturbed_buffers(self, m: int) -> dict | None:
        """What a run through a perturbation channel keeps beside the truth (as the native loop)."""
        if self.env.task.channel is None:
            return None
        out = {"measured": np.full((m, STATE_SIZE), np.nan), "applied": np.full((m, 2), np.nan)}
        if "z" in self.policy.signals:
            out["z_true"] = np.full((m, 5), np.nan)
        return out

    def _chunk(self, cref, k0, n, state, ctrl, tns, progress, pert=None):
        """The instants of one chunk, by the rules of :mod:`snakectl.sim.instant` with the policy
        in the controller's place; returns (samples recorded, stop or None). ``self._i`` is the
        instant being run, for an interrupt."""
        env, policy, task = self.env, self.policy, self.env.task
        physics, margin, every = env.physics, task.margin, self._every
        m = cref.t.size
        for i in range(m):
            self._i = i
            meas = physics.measurement()
            state[i] = meas
            why = shape_stop(meas[M_PHI : M_PHI + 2], margin, float(cref.t[i]))
            if why is not None:
                return i + 1, why
            if pert is not None:
                pert["measured"][i] = task.measured(physics)
                if "z_true" in pert and hasattr(policy, "true_error"):
                    z = policy.true_error()
                    pert["z_true"][i] = np.nan if z is None else z
            c0 = time.perf_counter_ns()
            action = policy(self._ts.observation if self._observation_only else self._ts)
            tns[i] = time.perf_counter_ns() - c0
            if np.shape(policy.output) != (policy.signals.size,):
                raise ValueError(
                    f"the policy {policy.name!r} returned an action of shape {np.shape(policy.output)}; "
                    "an action is the two joint-rate commands, shape (2,), rad/s"
                )
            ctrl[i] = policy.output
            if not (math.isfinite(action[CMD]) and math.isfinite(action[CMD + 1])):
                return i + 1, non_finite_stop(float(cref.t[i]))
            if k0 + i == n - 1:  # the run's last instant holds no command
                if pert is not None:
                    pert["applied"][i] = task.actuate(action[CMD : CMD + 2])
                return i + 1, None
            self._ts = env.step(action)
            if pert is not None:
                pert["applied"][i] = task.applied
            self._return += float(self._ts.reward)
            self._actions += 1
            if physics.failure is not None:
                return i + 1, Stop(physics.failure.reason, str(physics.failure))
            if progress is not None and (k0 + i) % every == 0:
                progress(k0 + i, n)
        return m, None


def record_episode(env, policy, out, progress=None) -> RunOutcome:
    """Run one episode of ``env`` under ``policy`` and write it as a run folder.

    Parameters
    ----------
    env : dm_control Environment or Gymnasium env
        Made by :func:`snakectl.envs.load`; its scenario names the run.
    policy : Policy or callable
        E.g. :func:`~snakectl.envs.tf_policy` or :func:`~snakectl.envs.random_policy`, or any
        callable returning the two joint rates (rad/s) of a ``TimeStep`` (``env`` a dm_control
        environment) or of an observation (``env`` a Gymnasium one); a non-finite action ends
        the run as a non-finite command does.
    out : str or Path
        The run folder (as ``snakectl run --out``).
    progress : callable, optional
        ``progress(k, n)``.

    Returns
    -------
    RunOutcome
        Its summary has the native run's keys, ``controller`` the policy's name, and ``episode``
        (``policy``, what reproduces it, e.g. ``seed`` and ``scale``, ``return``, ``actions``).
    """
    return run_scenario(
        dm_environment(env).task.scenario, out, progress=progress, loop=EpisodeLoop(env, policy)
    )


__all__ = ["EpisodeLoop", "record_episode"]
