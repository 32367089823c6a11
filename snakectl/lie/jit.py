"""Compilation settings shared by every numerical kernel of the package.

The controller has to run in microseconds per evaluation, which rules out plain numpy on 3x3
and 5x5 matrices (call overhead dominates). Every kernel is therefore compiled with numba in
nopython mode and cached on disk, so only the first import on a machine pays the compilation.
Set ``NUMBA_DISABLE_JIT=1`` to run the kernels as plain Python: they are written so that both
modes give the same numbers.

numba invalidates a cached kernel only when *its own* source file changes, not when a kernel
it calls (in another module) does, so a stale cache could run old code. The cache therefore
lives in a folder named after a hash of the sources of every layer that may hold a kernel
(:data:`KERNEL_LAYERS`; ``tests/test_layers.py`` checks that no other does), so that editing the
analysis, the I/O or the command line does not recompile anything:
``$XDG_CACHE_HOME/snakectl/numba-<hash>``, unless ``NUMBA_CACHE_DIR`` is set.
"""

from __future__ import annotations

import os
from pathlib import Path

import numba

from snakectl.lie.sources import KERNEL_LAYERS, source_hash


def _cache_dir() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(base) / "snakectl" / f"numba-{source_hash()}")


if not numba.config.CACHE_DIR:
    numba.config.CACHE_DIR = _cache_dir()

#: Decorator for the package's kernels: nopython, cached, no fast-math (results must match
#: plain IEEE arithmetic so that runs are reproducible across machines).
jit = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy")

#: :data:`jit` for the small leaf kernels (a 3x3 product, a group law, a workspace view):
#: inlined into their callers by numba, since a call that passes arrays costs about as much as
#: the arithmetic it does. Only leaves: inlining whole kernels would multiply compile times.
jit_inline = numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy", inline="always")


def jit_signature(signature):
    """:data:`jit` with an explicit signature, compiled (or loaded from the cache) at import.

    A kernel compiled for one signature can be handed to another kernel as a first-class
    function (``numba.types.FunctionType(signature)``): the receiving kernel is compiled once
    for every such function and cached, where a kernel taking a dispatcher argument would be
    specialised, and compiled again, in every process.
    """
    return numba.njit(signature, cache=True, nogil=True, fastmath=False, error_model="numpy")


__all__ = ["KERNEL_LAYERS", "jit", "jit_inline", "jit_signature"]
