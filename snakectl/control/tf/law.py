"""The tracking controller of Theorem 1, eqs (23)-(25), with its internal state alpha.

At each control instant the law reads the plant's pose g and shape phi, the reference
``(g_r, v_r, eta_r, eta_r_dot)``, and its own state ``alpha = (theta3, Q)`` in S^1 x SO(3),
and returns the body velocity v, the joint-rate command ``phi_dot = A_phi(phi) v`` and the rate
omega of alpha. With ``z_g = g~ f_g^-1``, ``z_eta = eta~ - f_eta`` and
``M = dR_{f_g^-1}(g~) dL_{z_g}(f_g)``::

    B_v   = M X(f_g) C                      B_w = -M d_alpha f_g Y
    P_g   = dR_{f_g^-1}(g~) (p_g - dL_{z_g} d_eta_r f_g eta_r_dot)
    P_eta = -eta_r_dot - d_eta_r f_eta eta_r_dot
    B     = B_v A(eta_r + f_eta)^-1 d_alpha f_eta Y + B_w
    P     = P_g - B_v A(eta_r + f_eta)^-1 P_eta
    omega = -B' (B B')^-1 (k_g z_g + P)
    v     = A(eta)^-1 (d_alpha f_eta Y omega - P_eta - k_eta z_eta)

(B_w uses dR_{f_g^-1}, as the derivation and the proof require; the paper's print of (23)
drops the inverse.) The ``"section5"`` variant is the one of the paper's simulations: the
eta_r_dot terms are not pre-compensated (P_eta = 0 and the eta_r_dot part of P_g dropped). The
``"full"`` variant keeps them, and then ``z_eta`` decays at rate k_eta and ``z_g`` at k_g.

The command is meant for a zero-order hold: :func:`control_step` returns the command to
hold over ``[t, t + dt)`` and moves alpha exactly along that constant omega to ``t + dt``
(``theta3 += omega_1 dt``, ``Q <- Q expm(skew(omega_2..4) dt)``).
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.control.base import Signals
from snakectl.control.loop import ERROR, STEP
from snakectl.control.tf.transverse import N_TRANSVERSE_WORK, transverse_to
from snakectl.kinematics.snake import A_eta_inv_to, A_phi_to, C_matrix_to
from snakectl.lie import se2
from snakectl.lie.jit import jit, jit_signature
from snakectl.lie.linalg import mm, mm_to, mmt_to, mv_to, solve_spd3_to, take, take2
from snakectl.lie.so3 import expm, expm_to, reorthonormalize, reorthonormalize_to, super_fibonacci

#: Layout of the law's output vector: the command, then the diagnostics.
SIGNALS = Signals.of_controller(
    (
        ("v", 2, "m/s, rad/s"),  # body velocity (v_l, v_theta) of the mid-segment
        ("omega", 4, "rad/s"),  # rate of alpha
        ("z", 5, "m, m, rad, -, -"),  # (z_g, z_eta)
        ("f", 5, "m, m, rad, -, -"),  # transverse function value (f_g, f_eta)
        ("xi", 5, "m, m, rad, -, -"),  # error state (g~, eta~)
        ("alpha", 10, "rad, -"),  # (theta3, Q row-major) at the control instant
    )
)
#: Width of the output vector.
OUT_SIZE = SIGNALS.size
# Offsets of the blocks, as compile-time constants for the kernels.
O_CMD = SIGNALS.slice("phi_dot_cmd").start
O_V = SIGNALS.slice("v").start
O_OMEGA = SIGNALS.slice("omega").start
O_Z = SIGNALS.slice("z").start
O_F = SIGNALS.slice("f").start
O_XI = SIGNALS.slice("xi").start
O_ALPHA = SIGNALS.slice("alpha").start
#: Entries of the controller state alpha = (theta3, Q row-major).
N_ALPHA = 10


#: Workspace entries :func:`_error_terms` takes before the transverse function's own.
_N_ERROR_WORK = 3 + 2 + 5 + 20 + 10 + 3 + 2 + 9 + 9 + 3 + 9
#: Workspace entries of one :func:`control_law` evaluation.
N_LAW_WORK = _N_ERROR_WORK + N_TRANSVERSE_WORK + 119  # + the law's own views, taken in control_law


@jit
def _error_terms(g, eta, g_r, eta_r, theta3, Q, cp, ws):
    """Everything both the law and the initialisation need: xi, f, z and the matrices, as views
    of the flat workspace ws; returns them and the first entry of ws still free."""
    gamma = cp[0]
    L = cp[4]
    prm = cp[5:]
    g_t, at = take(ws, 0, 3)
    eta_t, at = take(ws, at, 2)
    f, at = take(ws, at, 5)
    dfY, at = take2(ws, at, 5, 4)
    dfe, at = take2(ws, at, 5, 2)
    z_g, at = take(ws, at, 3)
    z_eta, at = take(ws, at, 2)
    dR_, at = take2(ws, at, 3, 3)
    M, at = take2(ws, at, 3, 3)
    f_g_inv, at = take(ws, at, 3)
    dL_z, at = take2(ws, at, 3, 3)  # dL(z_g), also used by the "full" variant
    se2.compose_to(se2.inverse_to(g_r, f_g_inv), g, g_t)  # f_g_inv as scratch for g_r^-1 first
    g_t[2] = se2.wrap_angle(g_t[2])
    eta_t[0] = eta[0] - eta_r[0]
    eta_t[1] = eta[1] - eta_r[1]
    transverse_to(theta3, Q, eta_r, gamma, prm, f, dfY, dfe, ws[at : at + N_TRANSVERSE_WORK])
    at += N_TRANSVERSE_WORK
    if L != 1.0:  # the L-snake's transverse function: the paper's seen through the dilation
        for i in range(2):
            f[i] *= L
            for j in range(4):
                dfY[i, j] *= L
            for j in range(2):
                dfe[i, j] *= L
    se2.inverse_to(f[:3], f_g_inv)
    se2.compose_to(g_t, f_g_inv, z_g)
    z_g[2] = se2.wrap_angle(z_g[2])
    z_eta[0] = eta_t[0] - f[3]
    z_eta[1] = eta_t[1] - f[4]
    se2.dR_to(f_g_inv, g_t, dR_)
    mm_to(dR_, se2.dL_to(z_g, dL_z), M)
    return g_t, eta_t, f, dfY, dfe, z_g, z_eta, dR_, M, dL_z, at


@jit
def control_law(g, phi, g_r, v_r, eta_r, eta_r_dot, theta3, Q, cp, out):
    """Evaluate (24)-(25) at one instant; write the output vector (layout :data:`SIGNALS`).

    One allocation per call (the workspace): every intermediate is a view of it.

    Parameters
    ----------
    g : ndarray, shape (3,)
        Pose of R_c (m, m, rad).
    phi : ndarray, shape (2,)
        Joint angles, rad.
    g_r : ndarray, shape (3,)
        Reference pose (m, m, rad).
    v_r : ndarray, shape (3,)
        Reference body velocity (m/s, m/s, rad/s).
    eta_r, eta_r_dot : ndarray, shape (2,)
        Reference shape and its rate (1/s).
    theta3 : float
        Controller state, rad.
    Q : ndarray, shape (3, 3)
        Controller state, a rotation.
    cp : ndarray
        :meth:`~snakectl.control.tf.spec.TFControllerSpec.packed`.
    out : ndarray, shape (OUT_SIZE,)
        Written in place.
    """
    gamma, k_g, k_eta, full, L = cp[0], cp[1], cp[2], cp[3], cp[4]
    ws = np.empty(N_LAW_WORK)
    eta, at = take(ws, 0, 2)
    eta[0] = math.tan(0.5 * phi[0])
    eta[1] = math.tan(0.5 * phi[1])
    g_t, eta_t, f, dfY, dfe, z_g, z_eta, dR_, M, dL_z, used = _error_terms(
        g, eta, g_r, eta_r, theta3, Q, cp, ws[at:]
    )
    at += used
    Cm, at = take2(ws, at, 3, 2)
    X_f, at = take2(ws, at, 3, 3)
    XC, at = take2(ws, at, 3, 2)
    B_v, at = take2(ws, at, 3, 2)
    B_w, at = take2(ws, at, 3, 4)
    eta_f, at = take(ws, at, 2)
    Af_inv, at = take2(ws, at, 2, 2)
    A_inv, at = take2(ws, at, 2, 2)
    AD, at = take2(ws, at, 2, 4)
    B, at = take2(ws, at, 3, 4)
    pg, at = take(ws, at, 3)
    from_ref, at = take(ws, at, 3)
    P, at = take(ws, at, 3)
    r3, at = take(ws, at, 3)
    s3, at = take(ws, at, 3)
    P_eta, at = take(ws, at, 2)
    r2, at = take(ws, at, 2)
    q2, at = take(ws, at, 2)
    BBt, at = take2(ws, at, 3, 3)
    omega, at = take(ws, at, 4)
    v, at = take(ws, at, 2)
    phi_dot, at = take(ws, at, 2)
    A_p, at = take2(ws, at, 2, 2)
    rhs, at = take(ws, at, 3)
    sol, at = take(ws, at, 3)

    C_matrix_to(gamma, Cm)
    mm_to(M, mm_to(se2.dL_to(f[:3], X_f), Cm, XC), B_v)  # X(f_g) = dL(f_g)
    mm_to(M, dfY[:3, :], B_w)
    for i in range(3):
        for j in range(4):
            B_w[i, j] = -B_w[i, j]
    Df_eta = dfY[3:, :]
    eta_f[0] = eta_r[0] + f[3]
    eta_f[1] = eta_r[1] + f[4]
    A_eta_inv_to(eta_f, Af_inv)
    Af_inv[0, 0] *= L  # A_L(eta)^-1 = diag(L, 1) A(eta)^-1
    Af_inv[0, 1] *= L
    mm_to(B_v, mm_to(Af_inv, Df_eta, AD), B)
    for i in range(3):
        for j in range(4):
            B[i, j] = B[i, j] + B_w[i, j]
    pg[0] = -(v_r[0] - g_t[1] * v_r[2])
    pg[1] = -(v_r[1] + g_t[0] * v_r[2])
    pg[2] = -v_r[2]
    if full > 0.5:
        mv_to(dL_z, mv_to(dfe[:3, :], eta_r_dot, r3), s3)
        mv_to(dfe[3:, :], eta_r_dot, r2)
        for i in range(3):
            from_ref[i] = pg[i] - s3[i]
        for i in range(2):
            P_eta[i] = -eta_r_dot[i] - r2[i]
    else:
        from_ref[:] = pg
        P_eta[:] = 0.0
    mv_to(dR_, from_ref, r3)
    mv_to(B_v, mv_to(Af_inv, P_eta, r2), s3)
    for i in range(3):
        P[i] = r3[i] - s3[i]
        rhs[i] = k_g * z_g[i] + P[i]
    solve_spd3_to(mmt_to(B, BBt), rhs, sol)
    mv_to(B.T, sol, omega)
    for i in range(4):
        omega[i] = -omega[i]
    mv_to(Df_eta, omega, r2)
    for i in range(2):
        q2[i] = r2[i] - P_eta[i] - k_eta * z_eta[i]
    A_eta_inv_to(eta, A_inv)
    A_inv[0, 0] *= L
    A_inv[0, 1] *= L
    mv_to(A_inv, q2, v)
    A_phi_to(phi, A_p)
    A_p[0, 0] /= L  # A_phi,L = A_phi diag(1/L, 1)
    A_p[1, 0] /= L
    mv_to(A_p, v, phi_dot)
    out[O_CMD : O_CMD + 2] = phi_dot
    out[O_V : O_V + 2] = v
    out[O_OMEGA : O_OMEGA + 4] = omega
    out[O_Z : O_Z + 3] = z_g
    out[O_Z + 3 : O_Z + 5] = z_eta
    out[O_F : O_F + 5] = f
    out[O_XI : O_XI + 3] = g_t
    out[O_XI + 3 : O_XI + 5] = eta_t
    out[O_ALPHA] = theta3
    for i in range(3):
        for j in range(3):
            out[O_ALPHA + 1 + 3 * i + j] = Q[i, j]


@jit
def advance_alpha(alpha, omega, dt):
    """Move alpha = (theta3, Q) along a constant omega for dt seconds, exactly, in place.

    Parameters
    ----------
    alpha : ndarray, shape (10,)
        (theta3 rad, Q row-major); updated in place.
    omega : ndarray, shape (4,)
        Rate, rad/s.
    dt : float
        Hold time, s.
    """
    ws = np.empty(3 + 6 * 9)
    w, at = take(ws, 0, 3)
    Q, at = take2(ws, at, 3, 3)
    E, at = take2(ws, at, 3, 3)
    QE, at = take2(ws, at, 3, 3)
    Qn, at = take2(ws, at, 3, 3)
    S1, at = take2(ws, at, 3, 3)
    S2, at = take2(ws, at, 3, 3)
    th = alpha[0] + omega[0] * dt
    alpha[0] = se2.wrap_angle(th)
    for i in range(3):
        w[i] = omega[1 + i] * dt
        for j in range(3):
            Q[i, j] = alpha[1 + 3 * i + j]
    mm_to(Q, expm_to(w, E, S1, S2), QE)
    reorthonormalize_to(QE, Qn, S1, S2)
    for i in range(3):
        for j in range(3):
            alpha[1 + 3 * i + j] = Qn[i, j]


@jit
def control_step(t, meas, g_r, v_r, eta_r, eta_r_dot, cp, alpha, dt, out):
    """:func:`control_law` at alpha, then :func:`advance_alpha` over the hold time dt.

    The compiled-controller kernel of :class:`snakectl.control.base.CompiledController`:
    ``meas`` is a plant measurement (g, phi, phi_dot); t is not used (the law is autonomous
    given the reference).
    """
    Q = alpha[1:10].reshape((3, 3))  # a view: alpha changes only after the law has run
    control_law(meas[0:3], meas[3:5], g_r, v_r, eta_r, eta_r_dot, alpha[0], Q, cp, out)
    advance_alpha(alpha, out[O_OMEGA : O_OMEGA + 4], dt)


@jit_signature(STEP)
def step_kernel(t, meas, g_r, v_r, eta_r, eta_r_dot, cp, alpha, dt, out):
    """:func:`control_step` compiled for :data:`snakectl.control.loop.STEP`: the kernel the
    compiled loops take as a first-class function."""
    control_step(t, meas, g_r, v_r, eta_r, eta_r_dot, cp, alpha, dt, out)


@jit
def tracking_error(meas, g_r, eta_r, cp, alpha, z_out):
    """The tracking error z = (z_g, z_eta) of a measurement at the controller state alpha,
    without moving alpha: the numbers :func:`control_law` computes for z from the same inputs.

    Parameters
    ----------
    meas : ndarray, shape (7,)
        A plant measurement (g m, m, rad; phi rad; phi_dot rad/s).
    g_r : ndarray, shape (3,)
    eta_r : ndarray, shape (2,)
    cp : ndarray
        :meth:`~snakectl.control.tf.spec.TFControllerSpec.packed`.
    alpha : ndarray, shape (10,)
    z_out : ndarray, shape (5,)
        Written: (z_g m, m, rad; z_eta).
    """
    ws = np.empty(2 + _N_ERROR_WORK + N_TRANSVERSE_WORK)
    eta, at = take(ws, 0, 2)
    eta[0] = math.tan(0.5 * meas[3])
    eta[1] = math.tan(0.5 * meas[4])
    Q = alpha[1:10].reshape((3, 3))
    res = _error_terms(meas[0:3], eta, g_r, eta_r, alpha[0], Q, cp, ws[at:])
    z_g, z_eta = res[5], res[6]
    z_out[0:3] = z_g
    z_out[3:5] = z_eta


@jit_signature(ERROR)
def error_kernel(meas, g_r, eta_r, cp, alpha, y, z_out):
    """The tracking error z = (z_g, z_eta) of a measurement, compiled for
    :data:`snakectl.control.loop.ERROR`: from the transverse function value f of the instant's
    output y (the law evaluated it at alpha before the step), by the operations of
    :func:`_error_terms`, so that the numbers are those of :func:`tracking_error` at that alpha
    without evaluating f again."""
    ws = np.empty(3 + 2 + 3)
    g_t, at = take(ws, 0, 3)
    eta_t, at = take(ws, at, 2)
    f_g_inv, at = take(ws, at, 3)
    f = y[O_F : O_F + 5]
    se2.compose_to(se2.inverse_to(g_r, f_g_inv), meas[0:3], g_t)
    g_t[2] = se2.wrap_angle(g_t[2])
    eta_t[0] = math.tan(0.5 * meas[3]) - eta_r[0]
    eta_t[1] = math.tan(0.5 * meas[4]) - eta_r[1]
    se2.inverse_to(f[:3], f_g_inv)
    se2.compose_to(g_t, f_g_inv, z_out[0:3])
    z_out[2] = se2.wrap_angle(z_out[2])
    z_out[3] = eta_t[0] - f[3]
    z_out[4] = eta_t[1] - f[4]


@jit
def _z_and_jacobian(g, eta, g_r, eta_r, theta3, Q, cp):
    """z and dz/d(omega) with plant and reference frozen: J = [B_w; -d_alpha f_eta Y]."""
    ws = np.empty(_N_ERROR_WORK + N_TRANSVERSE_WORK)
    _, _, _, dfY, _, z_g, z_eta, _, M, _, _ = _error_terms(g, eta, g_r, eta_r, theta3, Q, cp, ws)
    z = np.empty(5)
    z[:3] = z_g
    z[3:] = z_eta
    J = np.empty((5, 4))
    J[:3, :] = -mm(M, dfY[:3, :])
    J[3:, :] = -dfY[3:, :]
    return z, J


@jit
def _z_norms_on_grid(g, eta, g_r, eta_r, thetas, Qs, cp):
    out = np.empty((thetas.shape[0], Qs.shape[0]))
    for i in range(thetas.shape[0]):
        for j in range(Qs.shape[0]):
            z, _ = _z_and_jacobian(g, eta, g_r, eta_r, thetas[i], Qs[j].copy(), cp)
            out[i, j] = math.sqrt(np.sum(z * z))
    return out


def initial_alpha(g, phi, g_r, eta_r, spec, n_theta=24, n_rot=512, iterations=50):
    """The alpha(0) that minimises ||z(0)||: a grid search refined by Levenberg-Marquardt.

    The grid is deterministic (``n_theta`` equally spaced theta3 times ``n_rot``
    super-Fibonacci rotations), so the same inputs always give the same alpha(0).

    Parameters
    ----------
    g : array_like, shape (3,)
        Initial pose (m, m, rad).
    phi : array_like, shape (2,)
        Initial joint angles, rad.
    g_r : array_like, shape (3,)
        Reference pose at t = 0.
    eta_r : array_like, shape (2,)
        Reference shape at t = 0.
    spec : TFControllerSpec
    n_theta, n_rot : int
        Grid size.
    iterations : int
        Refinement steps.

    Returns
    -------
    alpha : ndarray, shape (10,)
        (theta3 rad, Q row-major).
    z_norm : float
        ||z(0)|| at that alpha.
    """
    cp = spec.packed()
    g = np.asarray(g, float)
    eta = np.tan(0.5 * np.asarray(phi, float))
    g_r = np.asarray(g_r, float)
    eta_r = np.asarray(eta_r, float)
    thetas = np.linspace(-np.pi, np.pi, n_theta, endpoint=False)
    Qs = np.ascontiguousarray(super_fibonacci(n_rot))
    norms = _z_norms_on_grid(g, eta, g_r, eta_r, thetas, Qs, cp)
    i, j = np.unravel_index(int(np.argmin(norms)), norms.shape)
    theta3, Q = float(thetas[i]), Qs[j].copy()
    z, J = _z_and_jacobian(g, eta, g_r, eta_r, theta3, Q, cp)
    cost = float(z @ z)
    lam = 1e-3
    for _ in range(iterations):
        step = -np.linalg.solve(J.T @ J + lam * np.eye(4), J.T @ z)
        th_new = float(se2.wrap_angle(theta3 + step[0]))
        Q_new = reorthonormalize(Q @ expm(step[1:]))
        z_new, J_new = _z_and_jacobian(g, eta, g_r, eta_r, th_new, Q_new, cp)
        c_new = float(z_new @ z_new)
        if c_new < cost:
            theta3, Q, z, J, cost = th_new, Q_new, z_new, J_new, c_new
            lam = max(lam / 3.0, 1e-9)
        else:
            lam *= 10.0
            if lam > 1e6:
                break
    alpha = np.concatenate([[theta3], Q.ravel()])
    return alpha, math.sqrt(cost)


__all__ = [
    "N_ALPHA",
    "OUT_SIZE",
    "SIGNALS",
    "advance_alpha",
    "control_law",
    "control_step",
    "initial_alpha",
    "tracking_error",
]
