"""Open-loop gaits: joint-rate commands that do not look at the state.

Used to validate the plants themselves (a slow undulation should roll without slip in MuJoCo)
independently of the TF controller. An open-loop controller has the controller interface of
:class:`snakectl.controller.TFController` (``update(...)`` returning the output vector), with
only the joint-rate command filled in; the TF quantities (z, f, alpha, ...) are NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from snakectl.controller import OUT_SIZE, OUT_SLICES


@dataclass(frozen=True)
class UndulationConfig:
    """A phase-shifted sinusoidal undulation around a centre shape.

    ``phi_i(t) = centre_i + A r(t) sin(2 pi f t - i * phase_lag)``, i = 0, 1, with the
    amplitude ramp ``r(t) = 3 u^2 - 2 u^3``, ``u = min(1, t / ramp_s)``, so that the command
    starts from zero without a step (a step in a joint-rate command is a torque impulse).

    Attributes
    ----------
    amplitude : float
        A, rad.
    frequency_hz : float
        f, Hz.
    phase_lag : float
        Lag of joint 2 behind joint 1, rad.
    centre : tuple of float
        Centre shape, rad.
    ramp_s : float
        Duration of the amplitude ramp, s.
    k_phi : float
        Gain of the joint-angle correction added to the feedforward rate, 1/s (0: pure
        feedforward). The velocity actuators lag under load, so pure feedforward lets the shape
        drift; the correction keeps the joints on the gait without looking at the body's motion.
    """

    amplitude: float = 0.4
    frequency_hz: float = 0.1
    phase_lag: float = math.pi / 2
    centre: tuple[float, float] = (2 * math.pi / 3, -2 * math.pi / 3)
    ramp_s: float = 2.0
    k_phi: float = 2.0

    def validate(self) -> None:
        """Raise ValueError on a setting outside its domain."""
        if not (0.0 <= self.amplitude < math.pi):
            raise ValueError(f"amplitude must lie in [0, pi), got {self.amplitude}")
        if not self.frequency_hz > 0.0:
            raise ValueError(f"frequency_hz must be positive, got {self.frequency_hz}")
        if not self.ramp_s >= 0.0:
            raise ValueError(f"ramp_s must be >= 0, got {self.ramp_s}")
        if not self.k_phi >= 0.0:
            raise ValueError(f"k_phi must be >= 0, got {self.k_phi}")

    def shape(self, t):
        """phi(t) and phi_dot(t) of the gait, each shape (..., 2)."""
        t = np.asarray(t, float)
        if self.ramp_s > 0:
            u = np.clip(t / self.ramp_s, 0.0, 1.0)
            r = 3 * u**2 - 2 * u**3
            dr = np.where(t < self.ramp_s, (6 * u - 6 * u**2) / self.ramp_s, 0.0)
        else:
            r, dr = np.ones_like(t), np.zeros_like(t)
        w = 2 * math.pi * self.frequency_hz
        phi = np.empty((*t.shape, 2))
        rate = np.empty((*t.shape, 2))
        for i in range(2):
            ph = w * t - i * self.phase_lag
            phi[..., i] = self.centre[i] + self.amplitude * r * np.sin(ph)
            rate[..., i] = self.amplitude * (dr * np.sin(ph) + r * w * np.cos(ph))
        return phi, rate


class OpenLoopController:
    """Plays an :class:`UndulationConfig` as a joint-rate command.

    Under a zero-order hold the command over ``[t, t + dt)`` is the mean rate of the gait over
    the period, ``(phi_d(t + dt) - phi_d(t)) / dt``, plus ``k_phi (phi_d(t) - phi)``.

    Parameters
    ----------
    gait : UndulationConfig
    """

    def __init__(self, gait: UndulationConfig):
        gait.validate()
        self.gait = gait
        self.time = 0.0
        self.out = np.full(OUT_SIZE, np.nan)

    def update(self, g, phi, g_r, v_r, eta_r, eta_r_dot, dt) -> np.ndarray:
        """The command to hold over [t, t + dt): only phi (rad) and dt (s) are used."""
        p, _ = self.gait.shape(np.array([self.time, self.time + dt]))
        self.out[OUT_SLICES["phi_dot_cmd"]] = (p[1] - p[0]) / dt + self.gait.k_phi * (p[0] - phi)
        self.time += dt
        return self.out


__all__ = ["OpenLoopController", "UndulationConfig"]
