"""The tracking-error system (16)-(20), its vector fields Z1..Z5 and their closed-form flows.

Error state ``xi = (g~, eta~)`` in SE(2) x R^2 with ``g~ = g_r^-1 g`` (m, m, rad) and
``eta~ = eta - eta_r``. With eta_r frozen, the control fields of (19) and their brackets,
``[X, Y] = (dY/dxi) X - (dX/dxi) Y``, are (``c = cos(xi3 - gamma*)``, ``s = sin(xi3 - gamma*)``)::

    Z1 = ( c,  s, 0, xi4 + eta_r1, -(xi5 + eta_r2))
    Z2 = ( 0,  0, 1, -1, 1)
    Z3 = [Z1, Z2] = ( s, -c, 0, 1, 1)
    Z4 = [Z1, Z3] = ( 0,  0, 0, -1, 1)
    Z5 = [Z2, Z3] = ( c,  s, 0, 0, 0)

At xi = 0 they span R^5 exactly when eta_r1 != eta_r2 (|det| = |eta_r1 - eta_r2|).

Flow of ``W = sum_i a_i Z_i`` for unit time, in closed form: xi3 moves by a2; the position
integrates a rotation, ``(xi1, xi2)(1) = (xi1, xi2)(0) + Q(xi3(0) - gamma*) S(a2) (a1 + a5, -a3)``
with ``S(u) = int_0^1 Q(u t) dt``; and each shape component obeys a scalar linear ODE,
``xi4' = a1 xi4 + b4`` and ``xi5' = -a1 xi5 + b5`` with ``b4 = a1 eta_r1 - a2 + a3 - a4`` and
``b5 = -a1 eta_r2 + a2 + a3 + a4``.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.lie.jit import jit, jit_inline

#: Below this |u|, the flow's scalar functions come from their Taylor series (rounding of the
#: closed forms grows like eps / u^2 there).
_SERIES_BELOW = 0.05


@jit
def fields(xi, eta_r, gamma):
    """The five vector fields Z1..Z5 at xi, as the columns of a 5x5 matrix.

    Parameters
    ----------
    xi : ndarray, shape (5,)
        Error state (m, m, rad, -, -).
    eta_r : ndarray, shape (2,)
        Reference shape, frozen.
    gamma : float
        gamma*, rad.

    Returns
    -------
    ndarray, shape (5, 5)
        Column i-1 is Z_i(xi).
    """
    c = math.cos(xi[2] - gamma)
    s = math.sin(xi[2] - gamma)
    Z = np.zeros((5, 5))
    Z[0, 0] = c
    Z[1, 0] = s
    Z[3, 0] = xi[3] + eta_r[0]
    Z[4, 0] = -(xi[4] + eta_r[1])
    Z[2, 1] = 1.0
    Z[3, 1] = -1.0
    Z[4, 1] = 1.0
    Z[0, 2] = s
    Z[1, 2] = -c
    Z[3, 2] = 1.0
    Z[4, 2] = 1.0
    Z[3, 3] = -1.0
    Z[4, 3] = 1.0
    Z[0, 4] = c
    Z[1, 4] = s
    return Z


@jit
def p_g(g_tilde, v_r):
    """The perturbation of (17) due to the reference motion, ``-dR_{g~}(e) v_r``.

    Parameters
    ----------
    g_tilde : ndarray, shape (3,)
        Pose error g_r^-1 g (m, m, rad).
    v_r : ndarray, shape (3,)
        Reference body velocity (m/s, m/s, rad/s).

    Returns
    -------
    ndarray, shape (3,)
        (m/s, m/s, rad/s).
    """
    out = np.empty(3)
    out[0] = -(v_r[0] - g_tilde[1] * v_r[2])
    out[1] = -(v_r[1] + g_tilde[0] * v_r[2])
    out[2] = -v_r[2]
    return out


@jit_inline
def _sinc_terms(u):
    """sigma(u) = sin(u)/u, kappa(u) = (1 - cos u)/u and their derivatives."""
    if abs(u) < _SERIES_BELOW:
        u2 = u * u
        sig = 1.0 - u2 / 6.0 * (1.0 - u2 / 20.0 * (1.0 - u2 / 42.0 * (1.0 - u2 / 72.0)))
        dsig = -u / 3.0 + u * u2 / 30.0 - u * u2 * u2 / 840.0 + u * u2 * u2 * u2 / 45360.0
        kap = u / 2.0 - u * u2 / 24.0 + u * u2 * u2 / 720.0 - u * u2 * u2 * u2 / 40320.0
        dkap = 0.5 - u2 / 8.0 + u2 * u2 / 144.0 - u2 * u2 * u2 / 5760.0
    else:
        su = math.sin(u)
        cu = math.cos(u)
        sig = su / u
        kap = (1.0 - cu) / u
        dsig = (u * cu - su) / (u * u)
        dkap = (u * su - (1.0 - cu)) / (u * u)
    return sig, dsig, kap, dkap


@jit_inline
def _expm1_over(u):
    """E(u) = (e^u - 1)/u and its derivative."""
    if abs(u) < _SERIES_BELOW:
        # E = sum_n u^n / (n+1)!,  E' = sum_n n u^(n-1) / (n+1)!
        e = 0.0
        de = 0.0
        fact = 1.0
        upow = 1.0
        uprev = 0.0
        for n in range(10):
            fact *= n + 1
            e += upow / fact
            de += n * uprev / fact
            uprev = upow
            upow *= u
        return e, de
    em1 = math.expm1(u)
    e = em1 / u
    de = (u * (em1 + 1.0) - em1) / (u * u)
    return e, de


@jit
def flow(a, xi0, eta_r, gamma):
    """The unit-time flow exp(sum_i a_i Z_i, xi0) in closed form.

    Parameters
    ----------
    a : ndarray, shape (5,)
        Coefficients of Z1..Z5.
    xi0 : ndarray, shape (5,)
        Initial point.
    eta_r : ndarray, shape (2,)
        Reference shape, frozen.
    gamma : float
        gamma*, rad.

    Returns
    -------
    ndarray, shape (5,)
    """
    out, _, _, _ = flow_jacobians(a, xi0, eta_r, gamma)
    return out


@jit
def flow_jacobians(a, xi0, eta_r, gamma):
    """The unit-time flow of sum_i a_i Z_i and its derivatives, all in closed form.

    Parameters
    ----------
    a : ndarray, shape (5,)
        Coefficients of Z1..Z5.
    xi0 : ndarray, shape (5,)
        Initial point.
    eta_r : ndarray, shape (2,)
        Reference shape, frozen.
    gamma : float
        gamma*, rad.

    Returns
    -------
    xi1 : ndarray, shape (5,)
        End point.
    d_xi0 : ndarray, shape (5, 5)
        d xi1 / d xi0.
    d_a : ndarray, shape (5, 5)
        d xi1 / d a.
    d_eta_r : ndarray, shape (5, 2)
        d xi1 / d eta_r (at fixed xi0).
    """
    return flow_jacobians_to(
        a, xi0, eta_r, gamma, np.empty(5), np.empty((5, 5)), np.empty((5, 5)), np.empty((5, 2))
    )


@jit
def flow_jacobians_to(a, xi0, eta_r, gamma, xi1, d_xi0, d_a, d_eta_r):
    """:func:`flow_jacobians` written into xi1 (5,), d_xi0 (5, 5), d_a (5, 5) and d_eta_r (5, 2);
    returns them. None of them may overlap a or xi0."""
    a1, a2, a3, a4, a5 = a[0], a[1], a[2], a[3], a[4]
    psi0 = xi0[2] - gamma
    c0 = math.cos(psi0)
    s0 = math.sin(psi0)
    sig, dsig, kap, dkap = _sinc_terms(a2)
    b = a1 + a5
    w0 = b
    w1 = -a3
    # S(a2) w, then rotated by Q(psi0)
    sw0 = sig * w0 - kap * w1
    sw1 = kap * w0 + sig * w1
    p0 = c0 * sw0 - s0 * sw1
    p1 = s0 * sw0 + c0 * sw1

    ep, dep = _expm1_over(a1)
    em, dem = _expm1_over(-a1)
    gp = math.exp(a1)
    gm = math.exp(-a1)
    b4 = a1 * eta_r[0] - a2 + a3 - a4
    b5 = -a1 * eta_r[1] + a2 + a3 + a4

    xi1[0] = xi0[0] + p0
    xi1[1] = xi0[1] + p1
    xi1[2] = xi0[2] + a2
    xi1[3] = gp * xi0[3] + b4 * ep
    xi1[4] = gm * xi0[4] + b5 * em

    d_xi0[:, :] = 0.0
    d_xi0[0, 0] = 1.0
    d_xi0[1, 1] = 1.0
    d_xi0[0, 2] = -p1
    d_xi0[1, 2] = p0
    d_xi0[2, 2] = 1.0
    d_xi0[3, 3] = gp
    d_xi0[4, 4] = gm

    d_a[:, :] = 0.0
    # position: d/d(a1) and d/d(a5) act on w0, d/d(a3) on w1 (with a minus), d/d(a2) on S
    r00 = c0 * sig - s0 * kap
    r10 = s0 * sig + c0 * kap
    r01 = -c0 * kap - s0 * sig
    r11 = -s0 * kap + c0 * sig
    d_a[0, 0] = r00
    d_a[1, 0] = r10
    d_a[0, 4] = r00
    d_a[1, 4] = r10
    d_a[0, 2] = -r01
    d_a[1, 2] = -r11
    dsw0 = dsig * w0 - dkap * w1
    dsw1 = dkap * w0 + dsig * w1
    d_a[0, 1] = c0 * dsw0 - s0 * dsw1
    d_a[1, 1] = s0 * dsw0 + c0 * dsw1
    d_a[2, 1] = 1.0
    d_a[3, 0] = gp * xi0[3] + eta_r[0] * ep + b4 * dep
    d_a[3, 1] = -ep
    d_a[3, 2] = ep
    d_a[3, 3] = -ep
    d_a[4, 0] = -gm * xi0[4] - eta_r[1] * em - b5 * dem
    d_a[4, 1] = em
    d_a[4, 2] = em
    d_a[4, 3] = em

    d_eta_r[:, :] = 0.0
    d_eta_r[3, 0] = a1 * ep
    d_eta_r[4, 1] = -a1 * em
    return xi1, d_xi0, d_a, d_eta_r


__all__ = ["fields", "flow", "flow_jacobians", "flow_jacobians_to", "p_g"]
