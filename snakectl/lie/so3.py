"""The rotation group SO(3), as far as the transverse function's state needs it.

The controller's internal state alpha = (theta3, Q) lives on S^1 x SO(3) and moves by
``Q_dot = Q skew(w)``. Under a zero-order hold on w this flow is exactly
``Q(t + dt) = Q(t) expm(skew(w) dt)``, computed here with Rodrigues' formula. The
transversality certificate needs a dense, deterministic, nearly uniform sample of SO(3):
:func:`super_fibonacci` gives one.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.lie.jit import jit, jit_inline
from snakectl.lie.linalg import mm_to

#: Below this rotation angle (rad), Rodrigues' coefficients come from their Taylor series.
_SMALL_ANGLE = 1e-4


@jit
def skew(w):
    """The skew-symmetric matrix of w, so that ``skew(w) @ u == cross(w, u)``.

    Parameters
    ----------
    w : ndarray, shape (3,)

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return skew_to(w, np.empty((3, 3)))


@jit_inline
def skew_to(w, out):
    """:func:`skew` written into out, shape (3, 3); returns out."""
    out[0, 0] = 0.0
    out[0, 1] = -w[2]
    out[0, 2] = w[1]
    out[1, 0] = w[2]
    out[1, 1] = 0.0
    out[1, 2] = -w[0]
    out[2, 0] = -w[1]
    out[2, 1] = w[0]
    out[2, 2] = 0.0
    return out


@jit
def expm(w):
    """The matrix exponential of skew(w) by Rodrigues' formula.

    Parameters
    ----------
    w : ndarray, shape (3,)
        Rotation vector, rad.

    Returns
    -------
    ndarray, shape (3, 3)
        A rotation matrix.
    """
    work = np.empty((2, 3, 3))
    return expm_to(w, np.empty((3, 3)), work[0], work[1])


@jit_inline
def expm_to(w, out, K, KK):
    """:func:`expm` written into out, shape (3, 3), with K and KK (3, 3) as scratch; returns out."""
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    th = math.sqrt(th2)
    if th < _SMALL_ANGLE:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    skew_to(w, K)
    mm_to(K, K, KK)
    for i in range(3):
        for j in range(3):
            out[i, j] = ((1.0 if i == j else 0.0) + a * K[i, j]) + b * KK[i, j]
    return out


@jit
def reorthonormalize(Q):
    """One Newton step of the polar decomposition, pulling Q back onto SO(3).

    Repeated products of rotations drift off SO(3) by rounding; one step of
    ``Q <- Q (3 I - Q' Q) / 2`` squares the distance to SO(3), so applying it after every
    update keeps ``Q' Q = I`` to machine precision at the cost of two 3x3 products.

    Parameters
    ----------
    Q : ndarray, shape (3, 3)
        A matrix close to a rotation.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    work = np.empty((2, 3, 3))
    return reorthonormalize_to(Q, np.empty((3, 3)), work[0], work[1])


@jit_inline
def reorthonormalize_to(Q, out, QtQ, N):
    """:func:`reorthonormalize` written into out, shape (3, 3), with QtQ and N (3, 3) as
    scratch; returns out. out must not be Q."""
    mm_to(Q.T, Q, QtQ)
    for i in range(3):
        for j in range(3):
            N[i, j] = 1.5 * (1.0 if i == j else 0.0) - 0.5 * QtQ[i, j]
    return mm_to(Q, N, out)


def super_fibonacci(n):
    """A deterministic, nearly uniform sample of n rotations (super-Fibonacci spiral).

    Parameters
    ----------
    n : int
        Number of rotations.

    Returns
    -------
    ndarray, shape (n, 3, 3)
        Rotation matrices.

    Notes
    -----
    M. Alexa, "Super-Fibonacci Spirals: Fast, Low-Discrepancy Sampling of SO(3)", CVPR 2022.
    The unit quaternions ``(r sin a, r cos a, R sin b, R cos b)`` with ``s = i + 1/2``,
    ``r = sqrt(s / n)``, ``R = sqrt(1 - s / n)``, ``a = 2 pi s / sqrt(2)``,
    ``b = 2 pi s / psi`` (psi the real root of ``psi^4 = psi + 4``) cover S^3 evenly.
    """
    phi = math.sqrt(2.0)
    psi = 1.533751168755204288118041
    s = np.arange(n) + 0.5
    r = np.sqrt(s / n)
    R = np.sqrt(1.0 - s / n)
    a = 2.0 * np.pi * s / phi
    b = 2.0 * np.pi * s / psi
    q = np.stack([r * np.sin(a), r * np.cos(a), R * np.sin(b), R * np.cos(b)], axis=1)
    return quaternion_to_matrix(q)


def quaternion_to_matrix(q):
    """Rotation matrices of unit quaternions.

    Parameters
    ----------
    q : ndarray, shape (..., 4)
        Quaternions (x, y, z, w); they are normalised first.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty((*q.shape[:-1], 3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


__all__ = [
    "expm",
    "expm_to",
    "quaternion_to_matrix",
    "reorthonormalize",
    "reorthonormalize_to",
    "skew",
    "skew_to",
    "super_fibonacci",
]
