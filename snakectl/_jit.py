"""Compilation settings shared by every numerical kernel of the package.

The controller has to run in tens of microseconds per evaluation, which rules out plain numpy
on 3x3 and 5x5 matrices (call overhead dominates). Every kernel is therefore compiled with
numba in nopython mode and cached on disk next to its module, so only the first import on a
machine pays the compilation. Set ``NUMBA_DISABLE_JIT=1`` to debug the kernels as plain
Python: they are written so that both modes give the same numbers.
"""

from __future__ import annotations

import numba

#: Decorator for the package's kernels: nopython, cached, no fast-math (results must match
#: plain IEEE arithmetic so that runs are reproducible across machines).
jit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")

__all__ = ["jit"]
