"""Compilation settings shared by every numerical kernel of the package.

The controller has to run in microseconds per evaluation, which rules out plain numpy on 3x3
and 5x5 matrices (call overhead dominates). Every kernel is therefore compiled with numba in
nopython mode and cached on disk, so only the first import on a machine pays the compilation.
Set ``NUMBA_DISABLE_JIT=1`` to run the kernels as plain Python: they are written so that both
modes give the same numbers.

numba invalidates a cached kernel only when *its own* source file changes, not when a kernel
it calls, or a constant it froze, in another module does, so a stale cache could run old code.
The cache therefore lives in a folder named after a digest of the sources of every module that
defines a kernel and of every package module those import, transitively
(:func:`snakectl.lie.sources.kernel_source_hash`, found by parsing the sources;
``tests/test_layers.py`` checks that the parse sees every module that uses numba):
``$XDG_CACHE_HOME/snakectl/numba-<hash>``. Editing a module no kernel module imports (a new
pure-Python controller, the analysis, the I/O, the command line) recompiles nothing. Each edit of
a kernel's sources makes a new folder, so at import the folders beyond the :data:`KEEP_CACHES`
most recently used, and unused for :data:`CACHE_GRACE`, are removed (:func:`prune_caches`).
``NUMBA_CACHE_DIR``, when set, is used as it is, and nothing is removed.
"""

from __future__ import annotations

import os
import re
import shutil
import time
import warnings
from pathlib import Path

import numba

from snakectl.lie.sources import kernel_source_hash, user_cache_dir

#: How many ``numba-<hash>`` folders (the current one included) the package keeps.
KEEP_CACHES = 3
#: Seconds since its last use within which a folder is kept whatever its rank: another process
#: (a sweep's workers, another checkout's run) may still be compiling into it.
CACHE_GRACE = 3600.0
#: The names of the folders the package makes, and the only ones :func:`prune_caches` removes.
_CACHE_NAME = re.compile(r"numba-[0-9a-f]+")


def prune_caches(current: Path, keep: int = KEEP_CACHES, grace: float = CACHE_GRACE) -> list[Path]:
    """Remove the ``numba-<hex>`` folders beside ``current`` but the ``keep`` most recently used
    and those used within the last ``grace`` seconds.

    ``current`` is marked as used (its modification time set to now) and always kept. Only
    directories (not symbolic links) named ``numba-<hex digits>`` in ``current``'s parent are
    considered; anything else there is left alone. Never raises: a folder another process is
    removing, or still reading (numba recompiles a kernel whose cache files vanished), or one
    this user may not remove is skipped.

    Parameters
    ----------
    current : Path
        The cache folder this process uses (``<cache>/snakectl/numba-<hash>``); created if missing.
    keep : int
        How many folders to keep, ``current`` included (at least 1).
    grace : float
        Seconds: a folder used (modified) more recently than this is kept as well.

    Returns
    -------
    list of Path
        The folders removed, the least recently used last.
    """
    removed: list[Path] = []
    try:
        current.mkdir(parents=True, exist_ok=True)
        os.utime(current)  # used now: it counts among the newest
        others = []
        with os.scandir(current.parent) as it:
            for e in it:
                try:
                    if (
                        e.name != current.name
                        and _CACHE_NAME.fullmatch(e.name)
                        and e.is_dir(follow_symlinks=False)
                    ):
                        others.append((e.stat(follow_symlinks=False).st_mtime, e.name))
                except OSError:  # vanished meanwhile
                    continue
    except OSError:
        return removed
    others.sort(reverse=True)
    cutoff = time.time() - grace
    for mtime, name in others[max(keep - 1, 0) :]:
        if mtime > cutoff:
            continue
        path = current.parent / name
        try:
            shutil.rmtree(path)
        except OSError:
            # removed by another process meanwhile, or not ours to remove: a folder left (or left
            # in part) is only a cache, and a failed import would be worse
            continue
        removed.append(path)
    return removed


def _cache_dir() -> Path:
    return user_cache_dir() / f"numba-{kernel_source_hash()}"


# the compiled loops take a controller's kernel and the channel's stages as first-class functions
# (that is what keeps them cached on disk); numba calls the feature experimental at every typing
warnings.filterwarnings(
    "ignore",
    message=".*First-class function type feature is experimental",
    category=numba.NumbaExperimentalFeatureWarning,
)

if not numba.config.CACHE_DIR:
    numba.config.CACHE_DIR = str(_cache_dir())
    prune_caches(Path(numba.config.CACHE_DIR))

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


def entry_point(kernel):
    """The compiled entry of a kernel of one signature (:func:`jit_signature`), for a caller in
    Python: the dispatcher types every argument at every call to choose an overload, which for
    the loops' records (some 60 arrays and 14 first-class functions) costs about 3 ms a call,
    where the entry point only unboxes them (about 0.7 ms). The kernel itself if it has not
    exactly one overload."""
    overloads = getattr(kernel, "overloads", None)
    if overloads is None or len(overloads) != 1:
        return kernel
    return next(iter(overloads.values())).entry_point


__all__ = ["CACHE_GRACE", "KEEP_CACHES", "entry_point", "jit", "jit_inline", "jit_signature", "prune_caches"]
