"""The TF tracking controller behind the :class:`~snakectl.control.base.Controller` protocol."""

from __future__ import annotations

import numpy as np

from snakectl.control.base import CompiledController, ContinuousForm, ControllerBase, Observation
from snakectl.control.tf.certificate import margins_along
from snakectl.control.tf.continuous import closed_loop_rhs, project
from snakectl.control.tf.law import (
    N_ALPHA,
    OUT_SIZE,
    SIGNALS,
    control_step,
    error_kernel,
    initial_alpha,
    step_kernel,
    tracking_error,
)
from snakectl.control.tf.spec import TFControllerSpec

#: Samples per block of the margins along a run.
_SERIES_BLOCK = 65536


class TFController(ControllerBase):
    """The law of Theorem 1 with its state alpha on S^1 x SO(3), for a zero-order-hold loop.

    Parameters
    ----------
    spec : TFControllerSpec
        Validated settings (gains already time-scaled if the scenario is).

    Attributes
    ----------
    alpha : ndarray, shape (10,)
        (theta3 rad, Q row-major), moved in place by every command.
    """

    name = "tf"
    signals = SIGNALS

    def __init__(self, spec: TFControllerSpec):
        self.spec = spec
        self.params = spec.packed()
        self.alpha = np.zeros(N_ALPHA)
        self.alpha[1::4] = 1.0  # Q = I until reset
        self.out = np.zeros(OUT_SIZE)
        self._meas = np.zeros(7)
        self._meas_true = np.zeros(7)
        self._z = np.zeros(5)

    @property
    def gamma(self) -> float:
        """gamma*, rad."""
        return self.spec.gamma

    @property
    def theta3(self) -> float:
        """Current theta3, rad."""
        return float(self.alpha[0])

    @property
    def Q(self) -> np.ndarray:
        """Current rotation part of alpha, shape (3, 3)."""
        return self.alpha[1:10].reshape(3, 3).copy()

    def reset(self, obs: Observation) -> dict:
        """alpha(0) minimising ||z(0)|| (:func:`~snakectl.control.tf.law.initial_alpha`)."""
        alpha0, z0 = initial_alpha(obs.g, obs.phi, obs.g_r, obs.eta_r, self.spec)
        self.alpha[:] = alpha0
        return {"alpha0": alpha0.tolist(), "z_norm0": z0, "method": "argmin ||z(0)||"}

    def rescale_time(self, ratio: float) -> None:
        """Run the law ``ratio`` times slower than the spec it was built with: gains k_g, k_eta of
        the spec / ratio, 1/s (a slow-down that varies along the run: ratio = s(t) / s_first), set
        by the loops at every instant whose sample carries a ratio. In place: the compiled loops
        set the same entries from :meth:`compiled`'s ``rate_slots``."""
        self.params[1] = self.spec.k_g / ratio
        self.params[2] = self.spec.k_eta / ratio

    def set_alpha(self, alpha) -> None:
        """Set alpha = (theta3 rad, Q row-major) directly, e.g. to restart from a recorded state."""
        self.alpha[:] = np.asarray(alpha, dtype=float)

    def command(self, obs: Observation, dt: float) -> np.ndarray:
        """The output vector (layout :data:`~snakectl.control.tf.law.SIGNALS`) at obs.t; alpha
        moves to t + dt. The array is reused by the next call."""
        m = self._meas
        m[0:3] = obs.g
        m[3:5] = obs.phi
        m[5:7] = obs.phi_dot
        control_step(
            obs.t, m, obs.g_r, obs.v_r, obs.eta_r, obs.eta_r_dot, self.params, self.alpha, dt, self.out
        )
        return self.out

    def error(self, obs: Observation) -> np.ndarray:
        """z = (z_g, z_eta) of ``obs`` at the current alpha, alpha unchanged (e.g. of the true
        state, when the controller reads a perturbed one). The array is reused by the next call."""
        m = self._meas_true
        m[0:3] = obs.g
        m[3:5] = obs.phi
        m[5:7] = obs.phi_dot
        tracking_error(m, obs.g_r, obs.eta_r, self.params, self.alpha, self._z)
        return self._z

    def compiled(self) -> CompiledController:
        """:func:`~snakectl.control.tf.law.control_step` with this controller's parameters and alpha,
        and its tracking error."""
        return CompiledController(step_kernel, self.params, self.alpha, *self._rates(), error=error_kernel)

    def continuous(self) -> ContinuousForm:
        """The closed loop with the kinematic model (:mod:`snakectl.control.tf.continuous`)."""
        return ContinuousForm(
            closed_loop_rhs,
            project,
            self.params,
            self.alpha,
            *self._rates(),
            error=error_kernel,
            geometry=(float(self.spec.gamma), float(self.spec.link_length)),
        )

    def _rates(self):
        """The gains' entries of :attr:`params` and their values at ratio 1 (:meth:`rescale_time`)."""
        return np.array([1, 2], dtype=np.int64), np.array([self.spec.k_g, self.spec.k_eta])

    def series(self, diagnostics: dict, eta_r: np.ndarray) -> dict:
        """The transversality margins along the run: ``sigma_min_H`` and ``tf_gap`` per sample
        (NaN where alpha is not finite)."""
        alpha = diagnostics["alpha"]
        ok = np.all(np.isfinite(alpha), axis=1)
        sig = np.full(alpha.shape[0], np.nan)
        gap = np.full(alpha.shape[0], np.nan)
        prm = self.spec.tf.packed()
        for a in range(0, alpha.shape[0], _SERIES_BLOCK):  # blocks: a long run's copies stay small
            sel = np.flatnonzero(ok[a : a + _SERIES_BLOCK]) + a
            if sel.size:
                s, g = margins_along(
                    np.ascontiguousarray(alpha[sel]), np.ascontiguousarray(eta_r[sel]), self.spec.gamma, prm
                )
                sig[sel], gap[sel] = s, g
        return {"sigma_min_H": sig, "tf_gap": gap}


__all__ = ["TFController"]
