"""A transversality certificate for the transverse function (conditions of Theorem 1).

Condition 1 (transversality) holds at ``(alpha, eta_r)`` when the 5x6 matrix of the proof of
Theorem 1::

    H = [ X(f_g) C            d_alpha f_g Y   ]
        [ A(eta_r + f_eta)    d_alpha f_eta Y ]

has rank 5; its smallest singular value is the margin. Condition 2 holds when
``eta_r1 + f_eta1 != eta_r2 + f_eta2``; the gap ``|eta_r1 + f_eta1 - eta_r2 - f_eta2|`` is its
margin. A certificate evaluates both over a dense deterministic sample of
alpha in S^1 x SO(3) for each eta_r it is given, and reports the worst case per eta_r: for the
paper's own parameters (eps = 1) the answer is a margin that varies with eta_r, not a plain
yes, because H loses rank on parts of S^1 x SO(3) for some of the eta_r the scenario visits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from snakectl.control.tf.spec import TFSpec
from snakectl.control.tf.transverse import transverse
from snakectl.kinematics.snake import C_matrix
from snakectl.lie.jit import jit
from snakectl.lie.se2 import X
from snakectl.lie.so3 import super_fibonacci


@jit
def h_matrix(theta3, Q, eta_r, gamma, prm):
    """The matrix H(alpha, eta_r) of the proof of Theorem 1 and the transverse function f.

    Parameters
    ----------
    theta3 : float
        rad.
    Q : ndarray, shape (3, 3)
    eta_r : ndarray, shape (2,)
    gamma : float
        gamma*, rad.
    prm : ndarray, shape (6,)
        :meth:`~snakectl.control.tf.spec.TFSpec.packed`.

    Returns
    -------
    H : ndarray, shape (5, 6)
    f : ndarray, shape (5,)
    """
    f, dfY, _ = transverse(theta3, Q, eta_r, gamma, prm)
    H = np.empty((5, 6))
    H[:3, :2] = X(f[:3]) @ C_matrix(gamma)
    e1 = eta_r[0] + f[3]
    e2 = eta_r[1] + f[4]
    H[3, 0] = e1
    H[3, 1] = -1.0
    H[4, 0] = -e2
    H[4, 1] = 1.0
    H[:, 2:] = dfY
    return H, f


@jit
def margins(theta3, Q, eta_r, gamma, prm):
    """Both margins at one point: (smallest singular value of H, condition-2 gap).

    Returns
    -------
    sigma_min : float
    gap : float
        ``|eta_r1 + f_eta1 - eta_r2 - f_eta2|``. Both NaN where H is not finite (a diverged run).
    """
    H, f = h_matrix(theta3, Q, eta_r, gamma, prm)
    HHt = H @ H.T
    if not np.all(np.isfinite(HHt)):  # alpha finite but so large that H overflows: no margin
        return np.nan, np.nan
    lam = np.linalg.eigvalsh(HHt)
    sig = math.sqrt(max(lam[0], 0.0))
    gap = abs(eta_r[0] + f[3] - eta_r[1] - f[4])
    return sig, gap


@jit
def _grid_margins(thetas, Qs, eta_r, gamma, prm, sig_out, gap_out):
    for i in range(thetas.shape[0]):
        for j in range(Qs.shape[0]):
            s, g = margins(thetas[i], Qs[j].copy(), eta_r, gamma, prm)
            sig_out[i, j] = s
            gap_out[i, j] = g


@jit
def margins_along(alpha, eta_r, gamma, prm):
    """Both margins along a trajectory of (alpha, eta_r).

    Parameters
    ----------
    alpha : ndarray, shape (n, 10)
        (theta3 rad, Q row-major) per sample.
    eta_r : ndarray, shape (n, 2)

    Returns
    -------
    sigma_min, gap : ndarray, shape (n,)
    """
    n = alpha.shape[0]
    sig = np.empty(n)
    gap = np.empty(n)
    for k in range(n):
        Q = alpha[k, 1:10].copy().reshape((3, 3))
        sig[k], gap[k] = margins(alpha[k, 0], Q, eta_r[k].copy(), gamma, prm)
    return sig, gap


@dataclass(frozen=True)
class CertificateEntry:
    """The worst case over the alpha sample for one eta_r.

    Attributes
    ----------
    eta_r : tuple of float
    sigma_min : float
        Smallest singular value of H over the sample (condition 1 margin).
    sigma_argmin : tuple of float
        (theta3, rotation vector of Q) where it was met, rad.
    gap_min : float
        Smallest condition-2 gap over the sample.
    fraction_below : float
        Share of samples with sigma_min(H) below the ``threshold`` of :func:`certify`.
    """

    eta_r: tuple[float, float]
    sigma_min: float
    sigma_argmin: tuple[float, float, float, float]
    gap_min: float
    fraction_below: float


@dataclass(frozen=True)
class Certificate:
    """The result of :func:`certify`.

    Attributes
    ----------
    entries : tuple of CertificateEntry
        One per eta_r.
    n_alpha : int
        Size of the alpha sample.
    threshold : float
        Margin under which a sample counts as (numerically) non-transverse.
    """

    entries: tuple[CertificateEntry, ...]
    n_alpha: int
    threshold: float

    @property
    def sigma_min(self) -> float:
        """Worst condition-1 margin over all eta_r."""
        return min(e.sigma_min for e in self.entries)

    @property
    def gap_min(self) -> float:
        """Worst condition-2 margin over all eta_r."""
        return min(e.gap_min for e in self.entries)

    @property
    def holds(self) -> bool:
        """Both margins above the threshold at every sampled point."""
        return self.sigma_min > self.threshold and self.gap_min > self.threshold


def certify(
    params: TFSpec, gamma: float, eta_rs, n_theta: int = 48, n_rot: int = 2048, threshold: float = 1e-3
) -> Certificate:
    """Evaluate both conditions of Theorem 1 on a dense sample of alpha, per eta_r.

    Parameters
    ----------
    params : TFSpec
    gamma : float
        gamma*, rad.
    eta_rs : array_like, shape (m, 2)
        Reference shapes to certify (e.g. the distinct values a scenario visits).
    n_theta, n_rot : int
        The sample: ``n_theta`` equally spaced theta3 times ``n_rot`` super-Fibonacci rotations.
    threshold : float
        Margin under which a point counts as failing.

    Returns
    -------
    Certificate
    """
    prm = params.packed()
    thetas = np.linspace(-np.pi, np.pi, n_theta, endpoint=False)
    Qs = np.ascontiguousarray(super_fibonacci(n_rot))
    sig = np.empty((n_theta, n_rot))
    gap = np.empty((n_theta, n_rot))
    entries = []
    for er in np.atleast_2d(np.asarray(eta_rs, dtype=float)):
        _grid_margins(thetas, Qs, er.copy(), float(gamma), prm, sig, gap)
        i, j = np.unravel_index(int(np.argmin(sig)), sig.shape)
        rv = Rotation.from_matrix(Qs[j]).as_rotvec()
        entries.append(
            CertificateEntry(
                eta_r=(float(er[0]), float(er[1])),
                sigma_min=float(sig[i, j]),
                sigma_argmin=(float(thetas[i]), *(float(x) for x in rv)),
                gap_min=float(gap.min()),
                fraction_below=float(np.mean(sig < threshold)),
            )
        )
    return Certificate(entries=tuple(entries), n_alpha=n_theta * n_rot, threshold=threshold)


__all__ = ["Certificate", "CertificateEntry", "certify", "h_matrix", "margins", "margins_along"]
