"""The Lie group SE(2) in the coordinates of the paper, eqs (3)-(7).

An element is ``g = (x, y, theta)``: a position in metres and an angle in radians. The
angle is kept on the real line (the universal cover) by the group law; :func:`wrap_angle`
folds it into (-pi, pi] where a distance is wanted. All functions are compiled kernels that
accept and return ``float64`` numpy arrays and may be called from Python or from other
kernels; the ``*_to`` forms write into a given ``out`` (which must not overlap the inputs)
for the controller's allocation-free kernels.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.lie.jit import jit, jit_inline


@jit_inline
def wrap_angle(a):
    """Fold an angle into (-pi, pi].

    Parameters
    ----------
    a : float
        Angle, rad.

    Returns
    -------
    float
        The same angle modulo 2 pi, in (-pi, pi], rad.
    """
    b = a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))
    if b <= -math.pi:
        b += 2.0 * math.pi
    return b


@jit
def rotation(theta):
    """The planar rotation Q(theta) of eq. (3).

    Parameters
    ----------
    theta : float
        Angle, rad.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    c = math.cos(theta)
    s = math.sin(theta)
    out = np.empty((2, 2))
    out[0, 0] = c
    out[0, 1] = -s
    out[1, 0] = s
    out[1, 1] = c
    return out


@jit
def compose(g1, g2):
    """The group product g1 g2 of eq. (3).

    Parameters
    ----------
    g1, g2 : ndarray, shape (3,)
        Elements (x m, y m, theta rad).

    Returns
    -------
    ndarray, shape (3,)
    """
    return compose_to(g1, g2, np.empty(3))


@jit_inline
def compose_to(g1, g2, out):
    """:func:`compose` written into out, shape (3,); returns out."""
    c = math.cos(g1[2])
    s = math.sin(g1[2])
    out[0] = g1[0] + c * g2[0] - s * g2[1]
    out[1] = g1[1] + s * g2[0] + c * g2[1]
    out[2] = g1[2] + g2[2]
    return out


@jit
def inverse(g):
    """The group inverse of eq. (4): g^-1 = (-Q(-theta) (x, y), -theta).

    Parameters
    ----------
    g : ndarray, shape (3,)
        Element (x m, y m, theta rad).

    Returns
    -------
    ndarray, shape (3,)
    """
    return inverse_to(g, np.empty(3))


@jit_inline
def inverse_to(g, out):
    """:func:`inverse` written into out, shape (3,); returns out."""
    c = math.cos(g[2])
    s = math.sin(g[2])
    out[0] = -(c * g[0] + s * g[1])
    out[1] = s * g[0] - c * g[1]
    out[2] = -g[2]
    return out


@jit
def dL(g1):
    """The differential of left translation, dL_{g1}(g2), eq. (5).

    It does not depend on the point g2 it is taken at.

    Parameters
    ----------
    g1 : ndarray, shape (3,)
        The translating element (x m, y m, theta rad).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return dL_to(g1, np.empty((3, 3)))


@jit_inline
def dL_to(g1, out):
    """:func:`dL` written into out, shape (3, 3); returns out."""
    c = math.cos(g1[2])
    s = math.sin(g1[2])
    out[0, 0] = c
    out[0, 1] = -s
    out[0, 2] = 0.0
    out[1, 0] = s
    out[1, 1] = c
    out[1, 2] = 0.0
    out[2, 0] = 0.0
    out[2, 1] = 0.0
    out[2, 2] = 1.0
    return out


@jit
def dR(g2, g1):
    """The differential of right translation by g2 taken at g1, dR_{g2}(g1), eq. (6).

    Parameters
    ----------
    g2 : ndarray, shape (3,)
        The translating element (x m, y m, theta rad).
    g1 : ndarray, shape (3,)
        The point the differential is taken at; only its angle enters.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return dR_to(g2, g1, np.empty((3, 3)))


@jit_inline
def dR_to(g2, g1, out):
    """:func:`dR` written into out, shape (3, 3); returns out."""
    c = math.cos(g1[2])
    s = math.sin(g1[2])
    out[0, 0] = 1.0
    out[0, 1] = 0.0
    out[0, 2] = -c * g2[1] - s * g2[0]
    out[1, 0] = 0.0
    out[1, 1] = 1.0
    out[1, 2] = -s * g2[1] + c * g2[0]
    out[2, 0] = 0.0
    out[2, 1] = 0.0
    out[2, 2] = 1.0
    return out


@jit
def X(g):
    """The matrix X(g) of eq. (7) whose columns are the left-invariant basis fields at g.

    Parameters
    ----------
    g : ndarray, shape (3,)
        Element (x m, y m, theta rad).

    Returns
    -------
    ndarray, shape (3, 3)
        Maps a body velocity (m/s, m/s, rad/s) to the coordinate rate of g.
    """
    return dL(g)


__all__ = [
    "X",
    "compose",
    "compose_to",
    "dL",
    "dL_to",
    "dR",
    "dR_to",
    "inverse",
    "inverse_to",
    "rotation",
    "wrap_angle",
]
