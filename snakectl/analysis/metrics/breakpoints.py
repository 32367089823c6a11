"""The change of z across each boundary between rows of the reference table, against its typical
change per control sample just before: how hard a new row kicks the error."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from snakectl.analysis.metrics.base import MetricContext, MetricSpec, MetricTerm
from snakectl.core.registry import register

#: Samples of z kept before a row boundary: its typical per-sample change is the median over the
#: 50 changes they make.
BEFORE = 51


def breakpoint_jumps(run, breakpoints) -> list[dict]:
    """Change of ||z|| across each row boundary reached, against its typical per-sample change.

    Parameters
    ----------
    run : RunResult
        A whole run, held in memory.
    breakpoints : sequence of float
        The row boundaries, s.

    Returns
    -------
    list of dict
        ``t``, ``z_before`` (last sample before t), ``z_after`` (first sample at or after t),
        ``jump`` = |z_after - z_before| (norm of the vector difference of z), and
        ``typical_step`` = median |z_{k+1} - z_k| over the 50 samples before t.
    """
    out = []
    z = run.z
    if z is None:
        return out
    for tb in breakpoints:
        k = int(np.searchsorted(run.t, tb - 1e-12))
        if k < 2 or k >= run.t.size:
            continue
        lo = max(0, k - BEFORE)
        steps = np.linalg.norm(np.diff(z[lo:k], axis=0), axis=1)
        out.append(
            {
                "t": float(tb),
                "z_before": float(np.linalg.norm(z[k - 1])),
                "z_after": float(np.linalg.norm(z[k])),
                "jump": float(np.linalg.norm(z[k] - z[k - 1])),
                "typical_step": float(np.median(steps)) if steps.size else 0.0,
                "jump_ratio": float(np.linalg.norm(z[k] - z[k - 1]) / max(np.median(steps), 1e-300))
                if steps.size
                else None,
            }
        )
    return out


class BreakpointsSpec(MetricSpec):
    """The change of z across each row boundary."""

    type: Literal["breakpoints"] = "breakpoints"
    """``breakpoints``: per boundary reached, ``t``, ``z_before``, ``z_after``, ``jump``,
    ``typical_step``, ``jump_ratio`` (empty without an error z)."""

    lists: ClassVar[tuple[str, ...]] = ("breakpoints",)
    needs: ClassVar[frozenset[str]] = frozenset({"z"})


class Breakpoints(MetricTerm):
    """``breakpoints``: the entries of :func:`breakpoint_jumps` folded in chunk by chunk, keeping
    only the last :data:`BEFORE` samples of z before the current chunk."""

    def __init__(self, spec: BreakpointsSpec | None = None, context: MetricContext | None = None):
        rows = () if context is None else context.rows
        self._pending = sorted({a for a, _ in rows[1:]})  # boundaries not reached yet, s
        self._jumps: list[dict] = []
        self._tail_z = None  # the last BEFORE samples of z before the current chunk
        self._n = 0
        self._has_z = False

    def add(self, chunk) -> None:
        z = chunk.z
        if z is not None:
            if np.any(np.isfinite(chunk.z_norm)):
                self._has_z = True
            self._fold(chunk.t, z)
        self._n += chunk.t.size

    def _fold(self, t, z) -> None:
        k0 = self._n  # global index of t[0]
        tail = self._tail_z if self._tail_z is not None else np.empty((0, z.shape[1]))
        zz = np.concatenate([tail, z])  # zz[i] is sample k0 - len(tail) + i
        off = k0 - tail.shape[0]
        while self._pending and self._pending[0] - 1e-12 <= t[-1]:
            tb = self._pending.pop(0)
            k = k0 + int(np.searchsorted(t, tb - 1e-12))  # first sample at or after tb
            if k < 2:
                continue
            i = k - off
            lo = max(0, i - BEFORE)
            steps = np.linalg.norm(np.diff(zz[lo:i], axis=0), axis=1)
            med = float(np.median(steps)) if steps.size else None
            jump = float(np.linalg.norm(zz[i] - zz[i - 1]))
            self._jumps.append(
                {
                    "t": float(tb),
                    "z_before": float(np.linalg.norm(zz[i - 1])),
                    "z_after": float(np.linalg.norm(zz[i])),
                    "jump": jump,
                    "typical_step": med if steps.size else 0.0,
                    "jump_ratio": jump / max(med, 1e-300) if steps.size else None,
                }
            )
        self._tail_z = zz[-BEFORE:].copy()

    def result(self) -> dict:
        # a z that was never finite measured no jump
        return {"breakpoints": list(self._jumps) if self._has_z else []}


register(
    "metric", "breakpoints", BreakpointsSpec, Breakpoints, summary="the change of z across each row boundary"
)

__all__ = ["BEFORE", "Breakpoints", "BreakpointsSpec", "breakpoint_jumps"]
