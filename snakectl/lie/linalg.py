"""Small dense linear algebra for the kernels.

For 2x2 to 5x6 matrices a plain loop beats a BLAS or LAPACK call, whose fixed cost (about a
third of a microsecond each) would otherwise dominate the controller's time budget. Each
product has a ``*_to`` form that writes into a given array: the controller's kernels use
those on views of one workspace, since a heap allocation costs about as much as a 3x3 product.
The allocating forms call them, so both give the same numbers. ``out`` must not overlap the
inputs.
"""

from __future__ import annotations

import math

import numpy as np

from snakectl.lie.jit import jit, jit_inline


@jit_inline
def take(ws, at, n):
    """A vector view of n entries of the flat workspace ws from entry at, and the next free entry."""
    return ws[at : at + n], at + n


@jit_inline
def take2(ws, at, rows, cols):
    """A (rows, cols) matrix view of the flat workspace ws from entry at, and the next free entry."""
    return ws[at : at + rows * cols].reshape((rows, cols)), at + rows * cols


@jit_inline
def mm_to(A, B, out):
    """Write the matrix product A @ B into out, shape (A.shape[0], B.shape[1]); returns out."""
    n, k = A.shape
    m = B.shape[1]
    for i in range(n):
        for j in range(m):
            out[i, j] = 0.0
        for p in range(k):
            a = A[i, p]
            if a != 0.0:
                for j in range(m):
                    out[i, j] += a * B[p, j]
    return out


@jit
def mm(A, B):
    """Matrix product A @ B for small matrices."""
    return mm_to(A, B, np.empty((A.shape[0], B.shape[1])))


@jit_inline
def mv_to(A, x, out):
    """Write the matrix-vector product A @ x into out, shape (A.shape[0],); returns out."""
    n, k = A.shape
    for i in range(n):
        s = 0.0
        for p in range(k):
            s += A[i, p] * x[p]
        out[i] = s
    return out


@jit
def mv(A, x):
    """Matrix-vector product A @ x for small matrices."""
    return mv_to(A, x, np.empty(A.shape[0]))


@jit_inline
def mmt_to(A, out):
    """Write A @ A.T into out, shape (A.shape[0], A.shape[0]); returns out."""
    n, k = A.shape
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for p in range(k):
                s += A[i, p] * A[j, p]
            out[i, j] = s
            out[j, i] = s
    return out


@jit
def mmt(A):
    """A @ A.T for a small matrix."""
    return mmt_to(A, np.empty((A.shape[0], A.shape[0])))


@jit_inline
def solve_spd3_to(S, b, out):
    """Write the solution x of S x = b into out, shape (3,), for a symmetric positive-definite
    3x3 S, by Cholesky; returns out.

    Writes NaNs if S is not numerically positive definite, so that a rank loss of B in the
    control law surfaces as a non-finite command instead of a silent garbage value.
    """
    l00 = S[0, 0]
    if not l00 > 0.0:
        out[:] = np.nan
        return out
    l00 = math.sqrt(l00)
    l10 = S[1, 0] / l00
    l20 = S[2, 0] / l00
    d1 = S[1, 1] - l10 * l10
    if not d1 > 0.0:
        out[:] = np.nan
        return out
    l11 = math.sqrt(d1)
    l21 = (S[2, 1] - l20 * l10) / l11
    d2 = S[2, 2] - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        out[:] = np.nan
        return out
    l22 = math.sqrt(d2)
    y0 = b[0] / l00
    y1 = (b[1] - l10 * y0) / l11
    y2 = (b[2] - l20 * y0 - l21 * y1) / l22
    out[2] = y2 / l22
    out[1] = (y1 - l21 * out[2]) / l11
    out[0] = (y0 - l10 * out[1] - l20 * out[2]) / l00
    return out


@jit
def solve_spd3(S, b):
    """Solve S x = b for a symmetric positive-definite 3x3 S (:func:`solve_spd3_to`)."""
    return solve_spd3_to(S, b, np.empty(3))


__all__ = ["mm", "mm_to", "mmt", "mmt_to", "mv", "mv_to", "solve_spd3", "solve_spd3_to", "take", "take2"]
