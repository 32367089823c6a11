"""The TF law in continuous time: the closed-loop vector field of Theorem 1's setting.

The law commands the body velocity v of the kinematic model, so in continuous time the closed
loop is one ODE on ``x = (g, phi, theta3, Q)`` (15 numbers)::

    g_dot = X(g) C v,   phi_dot = A_phi(phi) v,   theta3_dot = omega_1,   Q_dot = Q skew(omega_2..4)

with ``(v, omega)`` from the law at every instant. :func:`closed_loop_rhs` is that field and
:func:`project` pulls a step's end point back onto S^1 x SO(3); the integrator
(:mod:`snakectl.sim.continuous`) knows neither.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.control.base import CONTINUOUS_PROJECT, CONTINUOUS_RHS
from snakectl.control.tf.law import O_CMD, O_OMEGA, O_V, control_law
from snakectl.lie.jit import jit_signature
from snakectl.lie.se2 import wrap_angle
from snakectl.lie.so3 import reorthonormalize_to

#: Closed-loop state size: g (3), phi (2), theta3 (1), Q (9).
N_X = 15


@jit_signature(CONTINUOUS_RHS)
def closed_loop_rhs(X, g_r, v_r, eta_r, eta_r_dot, cp, out, dX):
    """The closed-loop rate dX at X; the law's output vector is written to ``out``.

    Parameters
    ----------
    X : ndarray, shape (15,)
        (g m, m, rad; phi rad; theta3 rad; Q row-major).
    g_r, v_r, eta_r, eta_r_dot : ndarray
        The reference at the stage time.
    cp : ndarray
        :meth:`~snakectl.control.tf.spec.TFControllerSpec.packed`.
    out : ndarray, shape (OUT_SIZE,)
        Written: the law's output (layout :data:`snakectl.control.tf.law.SIGNALS`).
    dX : ndarray, shape (15,)
        Written: the rate of X.
    """
    Q = X[6:15].reshape((3, 3))  # a view: X is only read here
    control_law(X[0:3], X[3:5], g_r, v_r, eta_r, eta_r_dot, X[5], Q, cp, out)
    gamma = cp[0]
    vl, vth = out[O_V], out[O_V + 1]
    psi = X[2] - gamma
    dX[0] = vl * math.cos(psi)
    dX[1] = vl * math.sin(psi)
    dX[2] = vth
    dX[3] = out[O_CMD]
    dX[4] = out[O_CMD + 1]
    w = out[O_OMEGA : O_OMEGA + 4]
    dX[5] = w[0]
    # Q skew(w) by columns: Q (w x e_j)
    for i in range(3):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        dX[6 + 3 * i + 0] = q1 * w[3] - q2 * w[2]
        dX[6 + 3 * i + 1] = -q0 * w[3] + q2 * w[1]
        dX[6 + 3 * i + 2] = q0 * w[2] - q1 * w[1]


@jit_signature(CONTINUOUS_PROJECT)
def project(X):
    """Pull X back onto S^1 x SO(3) after a step (theta3 wrapped, Q re-orthonormalised), in place."""
    X[5] = wrap_angle(X[5])
    ws = np.empty((3, 3, 3))
    reorthonormalize_to(X[6:15].reshape((3, 3)), ws[0], ws[1], ws[2])
    for i in range(3):
        for j in range(3):
            X[6 + 3 * i + j] = ws[0, i, j]


__all__ = ["N_X", "closed_loop_rhs", "project"]
