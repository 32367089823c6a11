"""The continuous-time closed loop on the exact kinematic model: the paper's own setting.

Theorem 1 is a statement about the continuous-time feedback. Here the closed-loop ODE on
``X = (g, phi, theta3, Q)`` (15 numbers)::

    g_dot = X(g) C v,   phi_dot = A_phi(phi) v,   theta3_dot = omega_1,   Q_dot = Q skew(omega_2..4)

with ``(v, omega)`` given by the law at every instant, is integrated by classical RK4 with the
law evaluated at each stage (the reference is sampled at the stage times), followed by a
projection of Q back onto SO(3) (a projection method keeps RK4's order). Unlike the
zero-order-hold loop of :mod:`snakectl.loop`, whose command is frozen over a period, this
reproduces the continuous-time decay rates k_g and k_eta to the integrator's accuracy.
"""

from __future__ import annotations

import math
import time

import numpy as np

from snakectl._jit import jit
from snakectl.controller import OUT_SIZE, control_law
from snakectl.kinematics import det_A_phi
from snakectl.loop import DEFAULT_STOP, RunResult, StopConditions
from snakectl.plants.base import STATE_SIZE
from snakectl.reference import Reference
from snakectl.se2 import wrap_angle
from snakectl.so3 import reorthonormalize

#: Closed-loop state size: g (3), phi (2), theta3 (1), Q (9).
N_X = 15

_OK, _NEAR_SINGULAR, _NON_FINITE = 0, 1, 2
#: Steps per call of the compiled kernel (the loop returns to Python between chunks for the
#: progress bar and Ctrl-C).
_CHUNK = 2000


@jit
def _rhs(X, g_r, v_r, eta_r, eta_r_dot, cp, out, dX):
    Q = X[6:15].copy().reshape((3, 3))
    control_law(X[0:3], X[3:5], g_r, v_r, eta_r, eta_r_dot, X[5], Q, cp, out)
    gamma = cp[0]
    vl, vth = out[0], out[1]
    psi = X[2] - gamma
    dX[0] = vl * math.cos(psi)
    dX[1] = vl * math.sin(psi)
    dX[2] = vth
    dX[3] = out[6]
    dX[4] = out[7]
    w = out[2:6]
    dX[5] = w[0]
    # Q skew(w) by columns: Q (w x e_j)
    for i in range(3):
        q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
        dX[6 + 3 * i + 0] = q1 * w[3] - q2 * w[2]
        dX[6 + 3 * i + 1] = -q0 * w[3] + q2 * w[1]
        dX[6 + 3 * i + 2] = q0 * w[2] - q1 * w[1]


@jit
def _run_chunk(X, k0, k1, dt, G, V, E, ED, GL, VL, EL, EDL, cp, lim, gap, state_out, ctrl_out):
    """RK4 steps k0 .. k1-1; returns (samples fully recorded so far, status).

    Reference arrays: (G, V, E, ED) on the half-step grid (index 2k = t_k, right limits) and
    (GL, VL, EL, EDL) on the step grid as left limits, for the last stage of each step.
    """
    out = np.empty(OUT_SIZE)
    tmp = np.empty(OUT_SIZE)
    k1v = np.empty(N_X)
    k2v = np.empty(N_X)
    k3v = np.empty(N_X)
    k4v = np.empty(N_X)
    Xs = np.empty(N_X)
    n = state_out.shape[0]
    for k in range(k0, k1):
        p1, p2 = X[3], X[4]
        state_out[k, 0:5] = X[0:5]
        if abs(p1) > lim or abs(p2) > lim or abs(p1 - p2) < gap:
            state_out[k, 5:7] = np.nan
            return k, _NEAR_SINGULAR
        j = 2 * k
        _rhs(X, G[j], V[j], E[j], ED[j], cp, out, k1v)
        state_out[k, 5] = out[6]
        state_out[k, 6] = out[7]
        ctrl_out[k, :] = out
        if not np.all(np.isfinite(out)):
            return k, _NON_FINITE
        if k + 1 >= n:
            return k + 1, _OK
        Xs[:] = X + 0.5 * dt * k1v
        _rhs(Xs, G[j + 1], V[j + 1], E[j + 1], ED[j + 1], cp, tmp, k2v)
        Xs[:] = X + 0.5 * dt * k2v
        _rhs(Xs, G[j + 1], V[j + 1], E[j + 1], ED[j + 1], cp, tmp, k3v)
        Xs[:] = X + dt * k3v
        if abs(det_A_phi(Xs[3:5])) < 1e-9:
            return k + 1, _NEAR_SINGULAR
        _rhs(Xs, GL[k + 1], VL[k + 1], EL[k + 1], EDL[k + 1], cp, tmp, k4v)
        X[:] = X + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        X[5] = wrap_angle(X[5])
        Q = reorthonormalize(X[6:15].copy().reshape((3, 3)))
        X[6:15] = Q.ravel()
        if not np.all(np.isfinite(X)):
            return k + 1, _NON_FINITE
    return k1, _OK


def run_continuous(
    reference: Reference,
    config,
    g0,
    phi0,
    alpha0,
    dt: float,
    n_steps: int,
    stop: StopConditions = DEFAULT_STOP,
    progress=None,
) -> RunResult:
    """Integrate the continuous-time closed loop with RK4 at step dt.

    Parameters
    ----------
    reference : Reference
    config : ControllerConfig
    g0 : array_like, shape (3,)
        Initial pose of R_c (m, m, rad).
    phi0 : array_like, shape (2,)
        Initial joint angles, rad.
    alpha0 : array_like, shape (10,)
        Initial (theta3 rad, Q row-major).
    dt : float
        Integration step, s.
    n_steps : int
        Number of samples (t = 0 .. (n_steps - 1) dt).
    stop : StopConditions
    progress : callable, optional
        ``progress(k, n)`` after each chunk.

    Returns
    -------
    RunResult
        ``state[:, 5:7]`` holds the instantaneous joint rate A_phi(phi) v; ``controller_ns``
        holds, per sample, the chunk's wall time divided by its four law evaluations per step.
    """
    config.validate()
    cp = config.packed()
    th = np.arange(2 * n_steps - 1) * (0.5 * dt)
    rh = reference.sample(th)
    G = np.ascontiguousarray(rh.g_r)
    V = np.ascontiguousarray(rh.v_r)
    E = np.ascontiguousarray(rh.eta_r)
    ED = np.ascontiguousarray(rh.eta_r_dot)
    rl = reference.sample(np.arange(n_steps) * dt, limit="left")
    GL, VL, EL, EDL = (np.ascontiguousarray(a) for a in (rl.g_r, rl.v_r, rl.eta_r, rl.eta_r_dot))
    X = np.zeros(N_X)
    X[0:3] = g0
    X[3:5] = phi0
    X[5] = alpha0[0]
    X[6:15] = alpha0[1:10]
    state = np.full((n_steps, STATE_SIZE), np.nan)
    ctrl = np.full((n_steps, OUT_SIZE), np.nan)
    tns = np.zeros(n_steps, dtype=np.int64)
    lim = math.pi - stop.singular_margin
    reason = message = None
    k = 0
    wall0 = time.perf_counter()
    try:
        while k < n_steps:
            k1 = min(n_steps, k + _CHUNK)
            c0 = time.perf_counter_ns()
            k_new, code = _run_chunk(
                X, k, k1, dt, G, V, E, ED, GL, VL, EL, EDL, cp, lim, stop.singular_margin, state, ctrl
            )
            per = (time.perf_counter_ns() - c0) / max(1, 4 * (k_new - k))
            tns[k:k_new] = int(per)
            k = k_new
            if progress is not None:
                progress(k, n_steps)
            if code == _NEAR_SINGULAR:
                reason = "near_singular_shape"
                message = (
                    f"the shape came within {stop.singular_margin} rad of a singularity at t = {k * dt:.4f} s"
                )
                break
            if code == _NON_FINITE:
                reason, message = "non_finite", f"the closed loop became non-finite at t = {k * dt:.4f} s"
                break
            if k1 == n_steps and k_new == n_steps:
                break
    except KeyboardInterrupt:
        reason, message = "interrupted", f"interrupted by the user at t = {k * dt:.4f} s"
    wall = time.perf_counter() - wall0
    rs = rh.take(slice(0, 2 * n_steps, 2))  # the step grid
    return RunResult.from_buffers(rs, state, ctrl, tns, k, reason, message, wall)


__all__ = ["N_X", "run_continuous"]
