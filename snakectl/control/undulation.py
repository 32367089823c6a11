"""Open-loop gaits: joint-rate commands that do not look at the body's motion.

Used to validate the plants themselves (a slow undulation should roll without slip in MuJoCo)
independently of the TF controller. The gait is a phase-shifted sinusoid around a centre shape,
``phi_i(t) = centre_i + A r(t) sin(2 pi f t - i * phase_lag)``, i = 0, 1, with the amplitude
ramp ``r(t) = 3 u^2 - 2 u^3``, ``u = min(1, t / ramp_s)``, so that the command starts from zero
without a step (a step in a joint-rate command is a torque impulse).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from snakectl.control.base import ControllerBase, Observation, Signals
from snakectl.core.registry import register
from snakectl.core.spec import Spec, Vec2, bounded
from snakectl.kinematics.snake import nominal_stance


class UndulationSpec(Spec):
    """An open-loop undulation around a centre shape."""

    type: Literal["undulation"] = "undulation"
    """``undulation``: an open-loop gait."""
    gamma: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = math.pi / 3
    """gamma*, rad: only places the frame R_c whose pose is recorded (and R_c on the MuJoCo model)."""
    amplitude: Annotated[float, Field(ge=0.0, lt=math.pi)] = 0.4
    """Amplitude A, rad."""
    frequency_hz: bounded(0.0, 100.0) = 0.1
    """Frequency f, Hz (at most 100: the servos cannot follow faster)."""
    phase_lag: bounded(-1e3, 1e3, lo_open=False) = math.pi / 2
    """Lag of joint 2 behind joint 1, rad (within +-1e3)."""
    centre: Vec2 | Literal["nominal"] = "nominal"
    """Centre shape ``[phi1, phi2]``, rad, or ``nominal`` for (2 gamma*, -2 gamma*)."""
    ramp_s: bounded(0.0, 1e6, lo_open=False) = 2.0
    """Duration of the amplitude ramp from 0, s (at most 1e6)."""
    k_phi: bounded(0.0, 1e4, lo_open=False) = 2.0
    """Gain of the joint-angle correction added to the feedforward rate, 1/s (0: pure feedforward). The
    velocity actuators lag under load, so pure feedforward lets the shape drift; the correction keeps the
    joints on the gait without looking at the body's motion.
    """

    def time_scaled(self, s: float) -> UndulationSpec:
        """The same gait slowed down by s: frequency / s, ramp x s, gain / s."""
        return self.model_copy(
            update={"frequency_hz": self.frequency_hz / s, "ramp_s": self.ramp_s * s, "k_phi": self.k_phi / s}
        )

    def centre_shape(self) -> tuple[float, float]:
        """The centre shape, rad."""
        c = nominal_stance(self.gamma) if self.centre == "nominal" else np.asarray(self.centre, float)
        return (float(c[0]), float(c[1]))

    def shape(self, t):
        """phi(t) and phi_dot(t) of the gait, each shape (..., 2), rad and rad/s."""
        t = np.asarray(t, float)
        if self.ramp_s > 0:
            u = np.clip(t / self.ramp_s, 0.0, 1.0)
            r = 3 * u**2 - 2 * u**3
            dr = np.where(t < self.ramp_s, (6 * u - 6 * u**2) / self.ramp_s, 0.0)
        else:
            r, dr = np.ones_like(t), np.zeros_like(t)
        w = 2 * math.pi * self.frequency_hz
        centre = self.centre_shape()
        phi = np.empty((*t.shape, 2))
        rate = np.empty((*t.shape, 2))
        for i in range(2):
            ph = w * t - i * self.phase_lag
            phi[..., i] = centre[i] + self.amplitude * r * np.sin(ph)
            rate[..., i] = self.amplitude * (dr * np.sin(ph) + r * w * np.cos(ph))
        return phi, rate


class UndulationController(ControllerBase):
    """Plays an :class:`UndulationSpec` as a joint-rate command.

    Under a zero-order hold the command over ``[t, t + dt)`` is the mean rate of the gait over
    the period, ``(phi_d(t + dt) - phi_d(t)) / dt``, plus ``k_phi (phi_d(t) - phi)``.

    Parameters
    ----------
    spec : UndulationSpec
    """

    name = "undulation"
    signals = Signals.of_controller((("phi_d", 2, "rad"),))

    def __init__(self, spec: UndulationSpec):
        self.spec = spec
        self.gamma = spec.gamma
        self.time = 0.0
        self.out = np.zeros(self.signals.size)
        self._cmd = self.signals.slice("phi_dot_cmd")
        self._phi_d = self.signals.slice("phi_d")

    def reset(self, obs: Observation) -> dict:
        self.time = 0.0
        return {"method": "open loop"}

    def command(self, obs: Observation, dt: float) -> np.ndarray:
        """The command to hold over [t, t + dt): only phi (rad) and dt (s) are used."""
        p, _ = self.spec.shape(np.array([self.time, self.time + dt]))
        self.out[self._cmd] = (p[1] - p[0]) / dt + self.spec.k_phi * (p[0] - obs.phi)
        self.out[self._phi_d] = p[0]
        # the gait's own clock, advanced by the hold (the plant's time is not looked at)
        self.time += dt
        return self.out


register("controller", "undulation", UndulationSpec, UndulationController, summary="an open-loop undulation")

__all__ = ["UndulationController", "UndulationSpec"]
