"""What a run produced: the control samples of the measurement, the controller's output and
the reference that were kept (every one, or every few of a long run), and how the run ended."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snakectl.control.base import Signals
from snakectl.core.stop import Stop, StopReason
from snakectl.plants.base import STATE
from snakectl.reference.table import ReferenceSamples


@dataclass
class RunResult:
    """What a run produced at its control instants (all of them, or those a
    :class:`~snakectl.sim.record.Recorder` kept), or one chunk of a run.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Control instants, s.
    state : ndarray, shape (n, STATE_SIZE)
        Plant measurements at t (layout :data:`snakectl.plants.base.STATE`).
    ctrl : ndarray, shape (n, signals.size)
        Controller outputs at t (layout ``signals``: the command, then the diagnostics).
    signals : Signals
        The controller's output layout.
    ref : ReferenceSamples
        Reference at t.
    controller_ns : ndarray, shape (n,)
        Wall time of each controller evaluation, ns.
    completed : bool
        True if the loop reached the scenario's duration.
    stop_reason : StopReason or None
        Machine-readable cause when not completed.
    stop_message : str or None
        Human-readable cause.
    wall_s : float
        Wall time of the loop, s.
    perturbed : dict of str to ndarray, or None
        For a run through a perturbation :class:`~snakectl.sim.channel.Channel`: ``measured``
        (n, STATE_SIZE), what the controller read; ``applied`` (n, 2), the joint rates the
        actuators held, rad/s; ``z_true`` (n, 5), the tracking error of the true state (when the
        controller has one). None for an unperturbed run, where all three are ``state``,
        ``command`` and ``z``.
    """

    t: np.ndarray
    state: np.ndarray
    ctrl: np.ndarray
    signals: Signals
    ref: ReferenceSamples
    controller_ns: np.ndarray
    completed: bool
    stop_reason: StopReason | None
    stop_message: str | None
    wall_s: float
    perturbed: dict | None = None

    @classmethod
    def from_buffers(
        cls,
        ref: ReferenceSamples,
        state,
        ctrl,
        signals,
        controller_ns,
        m: int,
        stop: Stop | None,
        wall_s,
        perturbed: dict | None = None,
    ) -> RunResult:
        """The first m samples of a loop's buffers (at least one), stopped by ``stop`` if not None."""
        m = max(1, min(m, ref.t.size))
        return cls(
            t=ref.t[:m],
            state=state[:m],
            ctrl=ctrl[:m],
            signals=signals,
            ref=ref.take(slice(m)),
            controller_ns=controller_ns[:m],
            completed=stop is None,
            stop_reason=None if stop is None else stop.reason,
            stop_message=None if stop is None else stop.message,
            wall_s=wall_s,
            perturbed=None if perturbed is None else {k: v[:m] for k, v in perturbed.items()},
        )

    def take(self, index) -> RunResult:
        """The samples at ``index`` (a slice or an index array), with this run's ending."""
        return RunResult(
            t=self.t[index],
            state=self.state[index],
            ctrl=self.ctrl[index],
            signals=self.signals,
            ref=self.ref.take(index),
            controller_ns=self.controller_ns[index],
            completed=self.completed,
            stop_reason=self.stop_reason,
            stop_message=self.stop_message,
            wall_s=self.wall_s,
            perturbed=None if self.perturbed is None else {k: v[index] for k, v in self.perturbed.items()},
        )

    def has(self, name: str) -> bool:
        """Whether the controller outputs a signal of this name."""
        return name in self.signals

    def signal(self, name: str) -> np.ndarray:
        """A named block of the controller outputs, shape (n, k)."""
        return self.ctrl[:, self.signals.slice(name)]

    def diagnostics(self) -> dict[str, np.ndarray]:
        """Every block of the controller outputs by name."""
        return {name: self.signal(name) for name in self.signals.names}

    @property
    def command(self) -> np.ndarray:
        """The joint-rate command, shape (n, 2), rad/s."""
        return self.signal("phi_dot_cmd")

    @property
    def z(self) -> np.ndarray | None:
        """(z_g, z_eta) of the true state, shape (n, 5), for a controller with a tracking error z;
        else None (the controller's own z, from what it measured, is :attr:`z_measured`)."""
        if self.perturbed is not None and "z_true" in self.perturbed:
            return self.perturbed["z_true"]
        return self.z_measured

    @property
    def z_measured(self) -> np.ndarray | None:
        """(z_g, z_eta) as the controller computed it from its measurements, shape (n, 5), or None."""
        return self.signal("z") if self.has("z") else None

    @property
    def applied(self) -> np.ndarray:
        """The joint rates the actuators held, shape (n, 2), rad/s (the command, unperturbed)."""
        return self.command if self.perturbed is None else self.perturbed["applied"]

    @property
    def z_norm(self) -> np.ndarray | None:
        """||z||, shape (n,), or None."""
        z = self.z
        return None if z is None else np.linalg.norm(z, axis=1)

    @property
    def g(self) -> np.ndarray:
        """Pose of R_c, shape (n, 3) (m, m, rad)."""
        return self.state[:, STATE.slice("g")]

    @property
    def phi(self) -> np.ndarray:
        """Joint angles, shape (n, 2), rad."""
        return self.state[:, STATE.slice("phi")]

    @property
    def phi_dot(self) -> np.ndarray:
        """Measured joint rates, shape (n, 2), rad/s."""
        return self.state[:, STATE.slice("phi_dot")]


__all__ = ["RunResult"]
