"""The transverse function of Theorem 2, eq. (34), with the shaping of Section V.

``f(alpha, eta_r) = exp(Z tau(theta3), exp(Z nu(Q), 0))`` on ``alpha = (theta3, Q)`` in
S^1 x SO(3), where ``Z a = sum_i a_i Z_i`` are the error-system fields with eta_r frozen, and::

    tau(theta3) = Delta_eps (e31 s3, e32 c3, 0, e31^2 e32 / 3 c3, -e31 e32^2 / 3 s3)
    nu(Q)       = Delta_eps (e54 Diag(1, d2, d3) Q1, e54^2 / 2 P Diag(d2 d3, d3, d2) Q3)
    Delta_eps   = Diag(eps, eps, eps^2, eps^3, eps^3),   P = [[0, -1, 0], [1, 0, 0]]

with Q1, Q3 the first and third columns of Q. Both flows have closed forms
(:mod:`snakectl.kinematics.error_system`), and so do all the derivatives the controller needs:
``d_alpha f Y`` (5x4), where ``alpha_dot = Y(alpha) omega`` means ``theta3_dot = omega_1`` and
``Q_dot = Q skew(omega_2..4)``, and ``d_eta_r f`` (5x2). The SE(2) part of f does not depend
on eta_r, so the first three rows of ``d_eta_r f`` are zero.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.kinematics.error_system import flow_jacobians
from snakectl.lie.jit import jit
from snakectl.lie.linalg import mm, mv

#: Number of entries in the packed parameter vector of :meth:`~snakectl.control.tf.spec.TFSpec.packed`.
N_TF_PARAMS = 6


@jit
def tau(theta3, prm):
    """tau(theta3) of Section V and its derivative.

    Parameters
    ----------
    theta3 : float
        First component of alpha, rad.
    prm : ndarray, shape (6,)
        :meth:`~snakectl.control.tf.spec.TFSpec.packed`.

    Returns
    -------
    value, derivative : ndarray, shape (5,)
    """
    e, e31, e32 = prm[0], prm[1], prm[2]
    s = math.sin(theta3)
    c = math.cos(theta3)
    k4 = e * e * e * e31 * e31 * e32 / 3.0
    k5 = e * e * e * e31 * e32 * e32 / 3.0
    val = np.empty(5)
    der = np.empty(5)
    val[0] = e * e31 * s
    val[1] = e * e32 * c
    val[2] = 0.0
    val[3] = k4 * c
    val[4] = -k5 * s
    der[0] = e * e31 * c
    der[1] = -e * e32 * s
    der[2] = 0.0
    der[3] = -k4 * s
    der[4] = -k5 * c
    return val, der


@jit
def _nu_of_columns(q1, q3, prm):
    """nu as the linear function of Q's first and third columns that it is."""
    e, e54, d2, d3 = prm[0], prm[3], prm[4], prm[5]
    h = e * e * e * e54 * e54 / 2.0
    out = np.empty(5)
    out[0] = e * e54 * q1[0]
    out[1] = e * e54 * d2 * q1[1]
    out[2] = e * e * e54 * d3 * q1[2]
    out[3] = -h * d3 * q3[1]
    out[4] = h * d2 * d3 * q3[0]
    return out


@jit
def nu(Q, prm):
    """nu(Q) of Section V and its derivatives along ``Q skew(e_k)``, k = 1, 2, 3.

    Parameters
    ----------
    Q : ndarray, shape (3, 3)
        Rotation part of alpha.
    prm : ndarray, shape (6,)
        :meth:`~snakectl.control.tf.spec.TFSpec.packed`.

    Returns
    -------
    value : ndarray, shape (5,)
    derivative : ndarray, shape (5, 3)
        Column k is d/ds nu(Q expm(s skew(e_k))) at s = 0.
    """
    val = _nu_of_columns(Q[:, 0], Q[:, 2], prm)
    der = np.empty((5, 3))
    zero = np.zeros(3)
    # (Q skew(e_k))[:, j] = Q (e_k x e_j): the first and third columns move as follows.
    der[:, 0] = _nu_of_columns(zero, -Q[:, 1], prm)
    der[:, 1] = _nu_of_columns(-Q[:, 2], Q[:, 0], prm)
    der[:, 2] = _nu_of_columns(Q[:, 1], zero, prm)
    return val, der


@jit
def transverse(theta3, Q, eta_r, gamma, prm):
    """The transverse function and its derivatives, all in closed form.

    Parameters
    ----------
    theta3 : float
        Angle component of alpha, rad.
    Q : ndarray, shape (3, 3)
        Rotation component of alpha.
    eta_r : ndarray, shape (2,)
        Reference shape.
    gamma : float
        gamma*, rad.
    prm : ndarray, shape (6,)
        :meth:`~snakectl.control.tf.spec.TFSpec.packed`.

    Returns
    -------
    f : ndarray, shape (5,)
        ``(f_g, f_eta)``: a point of SE(2) x R^2 (m, m, rad, -, -).
    dfY : ndarray, shape (5, 4)
        ``d_alpha f Y(alpha)``: the rate of f per unit of omega.
    df_eta_r : ndarray, shape (5, 2)
        ``d_eta_r f``.
    """
    zero5 = np.zeros(5)
    a_nu, dnu = nu(Q, prm)
    xi1, _, ja1, je1 = flow_jacobians(a_nu, zero5, eta_r, gamma)
    a_tau, dtau = tau(theta3, prm)
    f, jx2, ja2, je2 = flow_jacobians(a_tau, xi1, eta_r, gamma)
    dfY = np.empty((5, 4))
    dfY[:, 0] = mv(ja2, dtau)
    dfY[:, 1:] = mm(jx2, mm(ja1, dnu))
    df_eta_r = je2 + mm(jx2, je1)
    return f, dfY, df_eta_r


__all__ = ["N_TF_PARAMS", "nu", "tau", "transverse"]
