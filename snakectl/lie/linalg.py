"""Small dense linear algebra for the kernels.

For 2x2 to 5x6 matrices a plain loop beats a BLAS or LAPACK call, whose fixed cost (about a
third of a microsecond each) would otherwise dominate the controller's time budget.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.lie.jit import jit


@jit
def mm(A, B):
    """Matrix product A @ B for small matrices."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for p in range(k):
            a = A[i, p]
            if a != 0.0:
                for j in range(m):
                    out[i, j] += a * B[p, j]
    return out


@jit
def mv(A, x):
    """Matrix-vector product A @ x for small matrices."""
    n, k = A.shape
    out = np.zeros(n)
    for i in range(n):
        s = 0.0
        for p in range(k):
            s += A[i, p] * x[p]
        out[i] = s
    return out


@jit
def mmt(A):
    """A @ A.T for a small matrix."""
    n, k = A.shape
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for p in range(k):
                s += A[i, p] * A[j, p]
            out[i, j] = s
            out[j, i] = s
    return out


@jit
def solve_spd3(S, b):
    """Solve S x = b for a symmetric positive-definite 3x3 S by Cholesky.

    Returns NaNs if S is not numerically positive definite, so that a rank loss of B in the
    control law surfaces as a non-finite command instead of a silent garbage value.
    """
    l00 = S[0, 0]
    if not l00 > 0.0:
        return np.full(3, np.nan)
    l00 = math.sqrt(l00)
    l10 = S[1, 0] / l00
    l20 = S[2, 0] / l00
    d1 = S[1, 1] - l10 * l10
    if not d1 > 0.0:
        return np.full(3, np.nan)
    l11 = math.sqrt(d1)
    l21 = (S[2, 1] - l20 * l10) / l11
    d2 = S[2, 2] - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        return np.full(3, np.nan)
    l22 = math.sqrt(d2)
    y0 = b[0] / l00
    y1 = (b[1] - l10 * y0) / l11
    y2 = (b[2] - l20 * y0 - l21 * y1) / l22
    x = np.empty(3)
    x[2] = y2 / l22
    x[1] = (y1 - l21 * x[2]) / l11
    x[0] = (y0 - l10 * x[1] - l20 * x[2]) / l00
    return x


__all__ = ["mm", "mmt", "mv", "solve_spd3"]
