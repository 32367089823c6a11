"""Kinematics of the three-segment wheeled snake, eqs (9)-(15).

Configuration: ``g = (x, y, theta)`` in SE(2), the pose of the frame R_c (origin P_c on the
mid-segment's axle, midway between the two joints; x axis turned by gamma* from the
mid-segment's heading), and the shape ``phi = (phi1, phi2)``, rad. Every axle-to-joint distance
is L (1 m in the paper, whose equations assume it).

Link length. The non-slip constraint of the head axle ``J1 + L e(psi + phi1)`` reads
``L phi1_dot = v_l sin(phi1) - L v_theta (1 + cos(phi1))`` (and the tail's alike), so
``A_phi`` and ``A(eta)`` of a snake of link length L are the paper's times ``diag(1/L, 1)``,
while (9) is unchanged: the L-snake is the paper's snake seen through the dilation
``(x, y, theta) -> (L x, L y, theta)``, an automorphism of SE(2). The functions taking
``link_length`` say so; :mod:`snakectl.control.tf.law` uses the same fact for the controller.

Sign convention (derived from the two non-slip constraints of Section III): with
``psi = theta - gamma*`` the mid-segment heading, the joints sit at ``J1 = P_c + e(psi)`` and
``J2 = P_c - e(psi)``, the head heading is ``psi + phi1`` with its axle at
``J1 + e(psi + phi1)``, and the tail heading is ``psi - phi2`` with its axle at
``J2 - e(psi - phi2)``; ``e(a) = (cos a, sin a)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from snakectl.lie.jit import jit, jit_inline


@jit
def A_phi(phi):
    """The matrix A_phi(phi) of eq. (11): ``phi_dot = A_phi(phi) v``.

    Parameters
    ----------
    phi : ndarray, shape (2,)
        Joint angles, rad.

    Returns
    -------
    ndarray, shape (2, 2)
        Maps (v_l m/s, v_theta rad/s) to joint rates, rad/s.
    """
    return A_phi_to(phi, np.empty((2, 2)))


@jit_inline
def A_phi_to(phi, out):
    """:func:`A_phi` written into out, shape (2, 2); returns out."""
    out[0, 0] = math.sin(phi[0])
    out[0, 1] = -1.0 - math.cos(phi[0])
    out[1, 0] = -math.sin(phi[1])
    out[1, 1] = 1.0 + math.cos(phi[1])
    return out


@jit
def det_A_phi(phi):
    """det A_phi = 4 sin((phi1 - phi2)/2) cos(phi1/2) cos(phi2/2).

    Zero exactly at the singular shapes phi_i = pi and phi1 = phi2.

    Parameters
    ----------
    phi : ndarray, shape (2,)
        Joint angles, rad.

    Returns
    -------
    float
    """
    return 4.0 * math.sin(0.5 * (phi[0] - phi[1])) * math.cos(0.5 * phi[0]) * math.cos(0.5 * phi[1])


@jit
def near_singular(phi1, phi2, margin):
    """Whether the shape is within ``margin`` of a singular shape of A_phi.

    True when ``|phi_i| > pi - margin`` or ``|phi1 - phi2| < margin``: the one test every loop
    and plant uses to stop before A_phi (and the controller) becomes undefined.

    Parameters
    ----------
    phi1, phi2 : float
        Joint angles, rad.
    margin : float
        rad.

    Returns
    -------
    bool
    """
    lim = math.pi - margin
    return abs(phi1) > lim or abs(phi2) > lim or abs(phi1 - phi2) < margin


@jit
def A_eta(eta):
    """The matrix A(eta) of eq. (13): ``eta_dot = A(eta) v``.

    Parameters
    ----------
    eta : ndarray, shape (2,)
        Shape coordinates tan(phi / 2), dimensionless.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    out = np.empty((2, 2))
    out[0, 0] = eta[0]
    out[0, 1] = -1.0
    out[1, 0] = -eta[1]
    out[1, 1] = 1.0
    return out


@jit
def A_eta_inv(eta):
    """Inverse of A(eta): ``(1 / (eta1 - eta2)) [[1, 1], [eta2, eta1]]``.

    Parameters
    ----------
    eta : ndarray, shape (2,)
        Shape coordinates; must satisfy eta1 != eta2.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    return A_eta_inv_to(eta, np.empty((2, 2)))


@jit_inline
def A_eta_inv_to(eta, out):
    """:func:`A_eta_inv` written into out, shape (2, 2); returns out."""
    d = eta[0] - eta[1]
    out[0, 0] = 1.0 / d
    out[0, 1] = 1.0 / d
    out[1, 0] = eta[1] / d
    out[1, 1] = eta[0] / d
    return out


@jit
def C_matrix(gamma):
    """The matrix C of eq. (15): ``g_dot = X(g) C v``.

    Parameters
    ----------
    gamma : float
        Angle gamma* of R_c with respect to the mid-segment, rad.

    Returns
    -------
    ndarray, shape (3, 2)
    """
    return C_matrix_to(gamma, np.empty((3, 2)))


@jit_inline
def C_matrix_to(gamma, out):
    """:func:`C_matrix` written into out, shape (3, 2); returns out."""
    out[0, 0] = math.cos(gamma)
    out[0, 1] = 0.0
    out[1, 0] = -math.sin(gamma)
    out[1, 1] = 0.0
    out[2, 0] = 0.0
    out[2, 1] = 1.0
    return out


@jit
def phi_to_eta(phi):
    """eta = tan(phi / 2), eq. (12).

    Parameters
    ----------
    phi : ndarray, shape (2,)
        Joint angles in (-pi, pi), rad.

    Returns
    -------
    ndarray, shape (2,)
    """
    out = np.empty(2)
    out[0] = math.tan(0.5 * phi[0])
    out[1] = math.tan(0.5 * phi[1])
    return out


@jit
def eta_to_phi(eta):
    """phi = 2 atan(eta), the inverse of eq. (12), in (-pi, pi).

    Parameters
    ----------
    eta : ndarray, shape (2,)

    Returns
    -------
    ndarray, shape (2,)
        Joint angles, rad.
    """
    out = np.empty(2)
    out[0] = 2.0 * math.atan(eta[0])
    out[1] = 2.0 * math.atan(eta[1])
    return out


@jit
def body_velocity(phi, phi_dot, link_length=1.0):
    """The mid-segment velocity v = A_phi(phi)^-1 phi_dot (inverse of eq. 10).

    Parameters
    ----------
    phi : ndarray, shape (2,)
        Joint angles, rad; must be non-singular.
    phi_dot : ndarray, shape (2,)
        Joint rates, rad/s.
    link_length : float
        Axle-to-joint distance L, m (v_l scales with it).

    Returns
    -------
    ndarray, shape (2,)
        (v_l m/s, v_theta rad/s).
    """
    a = A_phi(phi)
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    out = np.empty(2)
    out[0] = link_length * (a[1, 1] * phi_dot[0] - a[0, 1] * phi_dot[1]) / det
    out[1] = (-a[1, 0] * phi_dot[0] + a[0, 0] * phi_dot[1]) / det
    return out


@jit
def phi_rate(phi, v, link_length=1.0):
    """Joint rates phi_dot = A_phi(phi) diag(1/L, 1) v, eq. (10) for a link length L.

    Parameters
    ----------
    phi : ndarray, shape (2,)
        Joint angles, rad.
    v : ndarray, shape (2,)
        (v_l m/s, v_theta rad/s).
    link_length : float
        Axle-to-joint distance L, m.

    Returns
    -------
    ndarray, shape (2,)
        rad/s.
    """
    vs = np.empty(2)
    vs[0] = v[0] / link_length
    vs[1] = v[1]
    return A_phi(phi) @ vs


@jit
def g_rate(g, v, gamma):
    """Pose rate of R_c, eq. (9): ``g_dot = X(g) C v``.

    Parameters
    ----------
    g : ndarray, shape (3,)
        Pose of R_c (m, m, rad).
    v : ndarray, shape (2,)
        (v_l m/s, v_theta rad/s).
    gamma : float
        gamma*, rad.

    Returns
    -------
    ndarray, shape (3,)
        (m/s, m/s, rad/s).
    """
    out = np.empty(3)
    psi = g[2] - gamma
    out[0] = v[0] * math.cos(psi)
    out[1] = v[0] * math.sin(psi)
    out[2] = v[1]
    return out


@dataclass(frozen=True)
class SegmentPoses:
    """Planar poses of the snake's parts, metres and radians, world frame.

    Attributes
    ----------
    p_c : ndarray, shape (2,)
        Origin of R_c, the mid-segment's axle centre.
    joint1, joint2 : ndarray, shape (2,)
        The head-side and tail-side joints.
    head_axle, tail_axle : ndarray, shape (2,)
        Axle centres of the head and tail segments.
    heading_mid, heading_head, heading_tail : float
        Segment headings (direction of travel at zero shape), rad.
    """

    p_c: np.ndarray
    joint1: np.ndarray
    joint2: np.ndarray
    head_axle: np.ndarray
    tail_axle: np.ndarray
    heading_mid: float
    heading_head: float
    heading_tail: float

    @property
    def axles(self) -> np.ndarray:
        """The three axle centres (tail, mid, head), shape (3, 2), m."""
        return np.stack([self.tail_axle, self.p_c, self.head_axle])

    def polyline(self) -> np.ndarray:
        """The snake's backbone from tail axle to head axle, shape (5, 2), m."""
        return np.stack([self.tail_axle, self.joint2, self.p_c, self.joint1, self.head_axle])


def segment_poses(g, phi, gamma, link_length=1.0):
    """Poses of the three segments, both joints and three axles from (g, phi).

    Parameters
    ----------
    g : array_like, shape (3,)
        Pose of R_c (x m, y m, theta rad).
    phi : array_like, shape (2,)
        Joint angles, rad.
    gamma : float
        gamma*, rad.
    link_length : float
        Axle-to-joint distance L, m (1 in the paper).

    Returns
    -------
    SegmentPoses
    """
    g = np.asarray(g, dtype=float)
    psi = float(g[2]) - gamma
    psi_h = psi + float(phi[0])
    psi_t = psi - float(phi[1])

    def e(a):
        return link_length * np.array([math.cos(a), math.sin(a)])

    p_c = g[:2].copy()
    j1 = p_c + e(psi)
    j2 = p_c - e(psi)
    return SegmentPoses(
        p_c=p_c,
        joint1=j1,
        joint2=j2,
        head_axle=j1 + e(psi_h),
        tail_axle=j2 - e(psi_t),
        heading_mid=psi,
        heading_head=psi_h,
        heading_tail=psi_t,
    )


def nominal_stance(gamma):
    """The nominal shape phi = (2 gamma*, -2 gamma*), where the three axles lie on R_c's x axis.

    Parameters
    ----------
    gamma : float
        gamma*, rad.

    Returns
    -------
    ndarray, shape (2,)
        rad.
    """
    return np.array([2.0 * gamma, -2.0 * gamma])


__all__ = [
    "A_eta",
    "A_eta_inv",
    "A_eta_inv_to",
    "A_phi",
    "A_phi_to",
    "C_matrix",
    "C_matrix_to",
    "SegmentPoses",
    "body_velocity",
    "det_A_phi",
    "eta_to_phi",
    "g_rate",
    "near_singular",
    "nominal_stance",
    "phi_rate",
    "phi_to_eta",
    "segment_poses",
]
