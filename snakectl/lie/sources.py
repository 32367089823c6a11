"""Digests of the package's own sources: the numba cache is named after those of the layers that
hold kernels (:mod:`snakectl.lie.jit`), and a run's summary records that of every file, so that a
study resumes only on results the same code computed."""

from __future__ import annotations

import hashlib
from pathlib import Path

#: The layers whose modules may define compiled kernels (and so name the cache).
KERNEL_LAYERS = ("core", "lie", "kinematics", "control", "reference", "plants", "sim")


def source_hash(layers: tuple[str, ...] | None = KERNEL_LAYERS) -> str:
    """SHA-256 (hex, 16 digits) of the sources of the package's ``layers`` (None: every file)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]  # the package
    dirs = [root] if layers is None else [root / layer for layer in layers]
    for p in sorted(q for d in dirs for q in d.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


__all__ = ["KERNEL_LAYERS", "source_hash"]
