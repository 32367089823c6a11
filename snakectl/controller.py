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

The command is meant for a zero-order hold: :meth:`TFController.update` returns the command to
hold over ``[t, t + dt)`` and moves alpha exactly along that constant omega to ``t + dt``
(``theta3 += omega_1 dt``, ``Q <- Q expm(skew(omega_2..4) dt)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from snakectl import se2
from snakectl._jit import jit
from snakectl._linalg import mm, mmt, mv, solve_spd3
from snakectl.kinematics import A_eta_inv, A_phi, C_matrix
from snakectl.so3 import expm, reorthonormalize, super_fibonacci
from snakectl.transverse import TFParams, transverse

VARIANTS = ("section5", "full")

#: Layout of the controller's output vector (see :data:`OUT_SLICES`).
OUT_FIELDS = (
    ("v", 2),  # body velocity (v_l m/s, v_theta rad/s)
    ("omega", 4),  # rate of alpha (rad/s)
    ("phi_dot_cmd", 2),  # joint-rate command, rad/s
    ("z", 5),  # (z_g, z_eta)
    ("f", 5),  # transverse function value (f_g, f_eta)
    ("xi", 5),  # error state (g~, eta~)
    ("alpha", 10),  # (theta3, Q row-major) at the control instant
)
OUT_SLICES = {}
_i = 0
for _name, _n in OUT_FIELDS:
    OUT_SLICES[_name] = slice(_i, _i + _n)
    _i += _n
OUT_SIZE = _i
del _i, _name, _n


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of the TF tracking law.

    Attributes
    ----------
    gamma : float
        gamma*, the angle of R_c with respect to the mid-segment, rad.
    k_g : float
        Gain on z_g, 1/s.
    k_eta : float
        Gain on z_eta, 1/s.
    variant : str
        ``"section5"`` (eta_r_dot not pre-compensated, as in the paper's simulation) or
        ``"full"``.
    tf : TFParams
        Transverse-function shaping.
    """

    gamma: float = math.pi / 3.0
    k_g: float = 1.0
    k_eta: float = 3.0
    variant: str = "section5"
    tf: TFParams = field(default_factory=TFParams)

    def validate(self) -> None:
        """Raise ValueError on a setting outside its domain."""
        if not (0.0 < abs(self.gamma) < math.pi / 2.0):
            raise ValueError(f"gamma must lie in (-pi/2, 0) or (0, pi/2), got {self.gamma!r}")
        for name in ("k_g", "k_eta"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val > 0.0):
                raise ValueError(f"{name} must be a positive finite number, got {val!r}")
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        self.tf.validate()

    def packed(self) -> np.ndarray:
        """(gamma, k_g, k_eta, full, eps, eps31, eps32, eps54, d2, d3) for the kernels."""
        full = 1.0 if self.variant == "full" else 0.0
        return np.concatenate([[self.gamma, self.k_g, self.k_eta, full], self.tf.packed()])


@jit
def _error_terms(g, eta, g_r, eta_r, theta3, Q, cp):
    """Everything both the law and the initialisation need: xi, f, z and the matrices."""
    gamma = cp[0]
    prm = cp[4:]
    g_t = se2.compose(se2.inverse(g_r), g)
    g_t[2] = se2.wrap_angle(g_t[2])
    eta_t = eta - eta_r
    f, dfY, dfe = transverse(theta3, Q, eta_r, gamma, prm)
    f_g = f[:3]
    f_g_inv = se2.inverse(f_g)
    z_g = se2.compose(g_t, f_g_inv)
    z_g[2] = se2.wrap_angle(z_g[2])
    z_eta = eta_t - f[3:]
    dR_ = se2.dR(f_g_inv, g_t)
    M = mm(dR_, se2.dL(z_g))
    return g_t, eta_t, f, dfY, dfe, z_g, z_eta, dR_, M


@jit
def control_law(g, phi, g_r, v_r, eta_r, eta_r_dot, theta3, Q, cp, out):
    """Evaluate (24)-(25) at one instant; write the output vector (layout OUT_FIELDS).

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
        Packed :class:`ControllerConfig`.
    out : ndarray, shape (OUT_SIZE,)
        Written in place.
    """
    gamma, k_g, k_eta, full = cp[0], cp[1], cp[2], cp[3]
    eta = np.empty(2)
    eta[0] = math.tan(0.5 * phi[0])
    eta[1] = math.tan(0.5 * phi[1])
    g_t, eta_t, f, dfY, dfe, z_g, z_eta, dR_, M = _error_terms(g, eta, g_r, eta_r, theta3, Q, cp)
    Cm = C_matrix(gamma)
    B_v = mm(M, mm(se2.X(f[:3]), Cm))
    B_w = -mm(M, dfY[:3, :])
    Df_eta = dfY[3:, :]
    Af_inv = A_eta_inv(eta_r + f[3:])
    B = mm(B_v, mm(Af_inv, Df_eta)) + B_w
    from_ref = np.empty(3)
    pg = np.empty(3)
    pg[0] = -(v_r[0] - g_t[1] * v_r[2])
    pg[1] = -(v_r[1] + g_t[0] * v_r[2])
    pg[2] = -v_r[2]
    P_eta = np.zeros(2)
    if full > 0.5:
        from_ref[:] = pg - mv(se2.dL(z_g), mv(dfe[:3, :], eta_r_dot))
        P_eta[:] = -eta_r_dot - mv(dfe[3:, :], eta_r_dot)
    else:
        from_ref[:] = pg
    P = mv(dR_, from_ref) - mv(B_v, mv(Af_inv, P_eta))
    rhs = k_g * z_g + P
    omega = -mv(B.T, solve_spd3(mmt(B), rhs))
    v = mv(A_eta_inv(eta), mv(Df_eta, omega) - P_eta - k_eta * z_eta)
    phi_dot = mv(A_phi(phi), v)
    out[0:2] = v
    out[2:6] = omega
    out[6:8] = phi_dot
    out[8:11] = z_g
    out[11:13] = z_eta
    out[13:18] = f
    out[18:21] = g_t
    out[21:23] = eta_t
    out[23] = theta3
    out[24:33] = Q.ravel()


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
    th = alpha[0] + omega[0] * dt
    alpha[0] = se2.wrap_angle(th)
    Q = alpha[1:10].copy().reshape((3, 3))
    Qn = reorthonormalize(mm(Q, expm(omega[1:4] * dt)))
    alpha[1:10] = Qn.ravel()


@jit
def control_step(g, phi, g_r, v_r, eta_r, eta_r_dot, alpha, cp, dt, out):
    """:func:`control_law` at alpha, then :func:`advance_alpha` over the hold time dt."""
    Q = alpha[1:10].copy().reshape((3, 3))
    control_law(g, phi, g_r, v_r, eta_r, eta_r_dot, alpha[0], Q, cp, out)
    advance_alpha(alpha, out[2:6], dt)


@jit
def _z_and_jacobian(g, eta, g_r, eta_r, theta3, Q, cp):
    """z and dz/d(omega) with plant and reference frozen: J = [B_w; -d_alpha f_eta Y]."""
    _, _, _, dfY, _, z_g, z_eta, _, M = _error_terms(g, eta, g_r, eta_r, theta3, Q, cp)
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


def initial_alpha(g, phi, g_r, eta_r, config, n_theta=24, n_rot=512, iterations=50):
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
    config : ControllerConfig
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
    cp = config.packed()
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


class TFController:
    """The TF tracking controller with its state alpha, for a zero-order-hold loop.

    Parameters
    ----------
    config : ControllerConfig
    alpha0 : array_like, shape (10,)
        Initial (theta3 rad, Q row-major), e.g. from :func:`initial_alpha`.
    """

    def __init__(self, config: ControllerConfig, alpha0):
        config.validate()
        self.config = config
        self._cp = config.packed()
        self.alpha = np.array(alpha0, dtype=float)
        self.out = np.zeros(OUT_SIZE)

    @property
    def theta3(self) -> float:
        """Current theta3, rad."""
        return float(self.alpha[0])

    @property
    def Q(self) -> np.ndarray:
        """Current rotation part of alpha, shape (3, 3)."""
        return self.alpha[1:10].reshape(3, 3).copy()

    def update(self, g, phi, g_r, v_r, eta_r, eta_r_dot, dt) -> np.ndarray:
        """Compute the command to hold over [t, t + dt) and move alpha to t + dt.

        Parameters
        ----------
        g : ndarray, shape (3,)
            Measured pose of R_c (m, m, rad).
        phi : ndarray, shape (2,)
            Measured joint angles, rad.
        g_r, v_r, eta_r, eta_r_dot : ndarray
            Reference pose (m, m, rad), body velocity (m/s, m/s, rad/s), shape, shape rate
            (1/s), at t.
        dt : float
            Hold time, s.

        Returns
        -------
        ndarray, shape (OUT_SIZE,)
            The output vector (layout :data:`OUT_FIELDS`); the joint-rate command is
            ``out[OUT_SLICES["phi_dot_cmd"]]``. The array is reused by the next call.
        """
        control_step(g, phi, g_r, v_r, eta_r, eta_r_dot, self.alpha, self._cp, dt, self.out)
        return self.out


__all__ = [
    "OUT_FIELDS",
    "OUT_SIZE",
    "OUT_SLICES",
    "VARIANTS",
    "ControllerConfig",
    "TFController",
    "advance_alpha",
    "control_law",
    "control_step",
    "initial_alpha",
]
