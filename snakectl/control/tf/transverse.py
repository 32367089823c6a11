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

from snakectl.kinematics.error_system import flow_jacobians_to
from snakectl.lie.jit import jit, jit_inline
from snakectl.lie.linalg import mm_to, mv_to, take, take2

#: Number of entries in the packed parameter vector of :meth:`~snakectl.control.tf.spec.TFSpec.packed`.
N_TF_PARAMS = 6


@jit_inline
def tau_to(theta3, prm, val, der):
    """tau(theta3) of Section V and its derivative, written into val and der.

    Parameters
    ----------
    theta3 : float
        First component of alpha, rad.
    prm : ndarray, shape (6,)
        :meth:`~snakectl.control.tf.spec.TFSpec.packed`.
    val, der : ndarray, shape (5,)
        Written: the value and the derivative in theta3 (per rad).

    Returns
    -------
    val, der : ndarray, shape (5,)
    """
    e, e31, e32 = prm[0], prm[1], prm[2]
    s = math.sin(theta3)
    c = math.cos(theta3)
    k4 = e * e * e * e31 * e31 * e32 / 3.0
    k5 = e * e * e * e31 * e32 * e32 / 3.0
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
def tau(theta3, prm):
    """tau(theta3) of Section V and its derivative (:func:`tau_to`), as new arrays of shape (5,)."""
    return tau_to(theta3, prm, np.empty(5), np.empty(5))


@jit_inline
def _nu_of_columns(q10, q11, q12, q30, q31, prm, out):
    """nu as the linear function of Q's first column (q10, q11, q12) and the first two entries
    of its third column (q30, q31) that it is, written into out."""
    e, e54, d2, d3 = prm[0], prm[3], prm[4], prm[5]
    h = e * e * e * e54 * e54 / 2.0
    out[0] = e * e54 * q10
    out[1] = e * e54 * d2 * q11
    out[2] = e * e * e54 * d3 * q12
    out[3] = -h * d3 * q31
    out[4] = h * d2 * d3 * q30


@jit_inline
def nu_to(Q, prm, val, der):
    """nu(Q) of Section V and its derivatives along ``Q skew(e_k)``, k = 1, 2, 3, written into
    val and der.

    Parameters
    ----------
    Q : ndarray, shape (3, 3)
        Rotation part of alpha.
    prm : ndarray, shape (6,)
        :meth:`~snakectl.control.tf.spec.TFSpec.packed`.
    val : ndarray, shape (5,)
        Written: the value.
    der : ndarray, shape (5, 3)
        Written: column k is d/ds nu(Q expm(s skew(e_k))) at s = 0.

    Returns
    -------
    val, der
    """
    _nu_of_columns(Q[0, 0], Q[1, 0], Q[2, 0], Q[0, 2], Q[1, 2], prm, val)
    # (Q skew(e_k))[:, j] = Q (e_k x e_j): the first and third columns move as follows.
    _nu_of_columns(0.0, 0.0, 0.0, -Q[0, 1], -Q[1, 1], prm, der[:, 0])
    _nu_of_columns(-Q[0, 2], -Q[1, 2], -Q[2, 2], Q[0, 0], Q[1, 0], prm, der[:, 1])
    _nu_of_columns(Q[0, 1], Q[1, 1], Q[2, 1], 0.0, 0.0, prm, der[:, 2])
    return val, der


@jit
def nu(Q, prm):
    """nu(Q) of Section V and its derivatives (:func:`nu_to`), as new arrays of shapes (5,) and (5, 3)."""
    return nu_to(Q, prm, np.empty(5), np.empty((5, 3)))


#: Workspace entries :func:`transverse_to` needs.
N_TRANSVERSE_WORK = 4 * 5 + 15 + 5 + 2 * (25 + 25 + 10) + 15  # the views taken below, in order


@jit
def transverse_to(theta3, Q, eta_r, gamma, prm, f, dfY, df_eta_r, ws):
    """The transverse function and its derivatives, all in closed form, written into f, dfY
    and df_eta_r with the flat workspace ws (at least :data:`N_TRANSVERSE_WORK` entries).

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
    f : ndarray, shape (5,)
        Written: ``(f_g, f_eta)``, a point of SE(2) x R^2 (m, m, rad, -, -).
    dfY : ndarray, shape (5, 4)
        Written: ``d_alpha f Y(alpha)``, the rate of f per unit of omega.
    df_eta_r : ndarray, shape (5, 2)
        Written: ``d_eta_r f``.
    ws : ndarray, shape (>= N_TRANSVERSE_WORK,)
        Scratch.
    """
    a_nu, at = take(ws, 0, 5)
    zero5, at = take(ws, at, 5)
    a_tau, at = take(ws, at, 5)
    dtau, at = take(ws, at, 5)
    dnu, at = take2(ws, at, 5, 3)
    xi1, at = take(ws, at, 5)
    jx1, at = take2(ws, at, 5, 5)
    ja1, at = take2(ws, at, 5, 5)
    je1, at = take2(ws, at, 5, 2)
    jx2, at = take2(ws, at, 5, 5)
    ja2, at = take2(ws, at, 5, 5)
    je2, at = take2(ws, at, 5, 2)
    ja1_dnu, at = take2(ws, at, 5, 3)
    zero5[:] = 0.0
    nu_to(Q, prm, a_nu, dnu)
    flow_jacobians_to(a_nu, zero5, eta_r, gamma, xi1, jx1, ja1, je1)
    tau_to(theta3, prm, a_tau, dtau)
    flow_jacobians_to(a_tau, xi1, eta_r, gamma, f, jx2, ja2, je2)
    mv_to(ja2, dtau, dfY[:, 0])
    mm_to(ja1, dnu, ja1_dnu)
    mm_to(jx2, ja1_dnu, dfY[:, 1:])
    mm_to(jx2, je1, df_eta_r)
    for i in range(5):
        for j in range(2):
            df_eta_r[i, j] = je2[i, j] + df_eta_r[i, j]
    return f, dfY, df_eta_r


@jit
def transverse(theta3, Q, eta_r, gamma, prm):
    """The transverse function and its derivatives (:func:`transverse_to`), as new arrays.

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
    return transverse_to(
        theta3,
        Q,
        eta_r,
        gamma,
        prm,
        np.empty(5),
        np.empty((5, 4)),
        np.empty((5, 2)),
        np.empty(N_TRANSVERSE_WORK),
    )


__all__ = ["N_TF_PARAMS", "N_TRANSVERSE_WORK", "nu", "nu_to", "tau", "tau_to", "transverse", "transverse_to"]
