"""Recovery from the pushes of ``perturbations.pushes``: per push, ||z|| just before it, its peak,
and how long after the push ends ||z|| takes to come back to where it was."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from snakectl.analysis.metrics.base import MetricContext, MetricSpec, MetricTerm, z_norm_or_nan
from snakectl.core.registry import register


class PushWatch:
    """Recovery from one push acting over the control instants ``[t0, t1)``: ||z|| at the last
    instant before it, its peak from t0 on, and how long after t1 it takes to return to (at or
    below) that value; watched until ``t_next`` (the next push's start), after which a push that
    has not recovered stays unrecovered (``recovery_s`` None). Times in s."""

    def __init__(self, t0: float, t1: float, t_next: float = np.inf):
        self.t0, self.t1, self.t_next = t0, t1, t_next
        self.z_before = None
        self.z_peak = None
        self.t_recovered = None

    def add(self, t, zn) -> None:
        """Fold in ||z|| (zn, NaN where unknown) at the instants t, s."""
        if self.t_recovered is not None:
            return
        before = (t < self.t0 - 1e-12) & np.isfinite(zn)
        if np.any(before):
            self.z_before = float(zn[before][-1])
        after = (t >= self.t0 - 1e-12) & (t < self.t_next - 1e-12) & np.isfinite(zn)
        if not np.any(after):
            return
        ta, za = t[after], zn[after]
        # a push at t = 0 has no value before it to recover to: its peak only
        level = -np.inf if self.z_before is None else self.z_before
        back = np.flatnonzero((ta >= self.t1 - 1e-12) & (za <= level))
        upto = za if back.size == 0 else za[: back[0] + 1]
        peak = float(upto.max())
        self.z_peak = peak if self.z_peak is None else max(self.z_peak, peak)
        if back.size:
            self.t_recovered = float(ta[back[0]])

    def summary(self) -> dict:
        """The push's entry of ``metrics.pushes``."""
        return {
            "t_start_s": self.t0,
            "t_end_s": self.t1,
            "z_before": self.z_before,
            "z_peak": self.z_peak,
            "recovery_s": None if self.t_recovered is None else self.t_recovered - self.t1,
        }


class PushesSpec(MetricSpec):
    """Recovery of ||z|| from each push (a run with ``perturbations.pushes``)."""

    type: Literal["pushes"] = "pushes"
    """``pushes``: ``pushes`` (per push ``t_start_s``, ``t_end_s``, ``z_before``, ``z_peak``,
    ``recovery_s``), ``push_recovery_s_max``, ``push_z_peak_max``."""

    keys: ClassVar[tuple[str, ...]] = ("push_recovery_s_max", "push_z_peak_max")
    lists: ClassVar[tuple[str, ...]] = ("pushes",)
    needs: ClassVar[frozenset[str]] = frozenset({"pushes", "z"})


class Pushes(MetricTerm):
    """``pushes`` in the scenario's order (``recovery_s``: from t1 until ||z|| is back at or below
    ``z_before``, None if it is not before the next later push or the run's end, or if the push
    starts at t = 0), ``push_recovery_s_max`` (None if any did not recover) and
    ``push_z_peak_max`` (None if a push had no sample)."""

    def __init__(self, spec: PushesSpec | None, context: MetricContext):
        starts = [a for a, _ in context.pushes]
        # each push is watched until the next one that starts later (pushes together share it)
        self._pushes = [
            PushWatch(a, b, min((c for c in starts if c > a + 1e-12), default=np.inf))
            for a, b in context.pushes
        ]

    def add(self, chunk) -> None:
        zn = z_norm_or_nan(chunk)
        for p in self._pushes:
            p.add(chunk.t, zn)

    def result(self) -> dict:
        pushes = [p.summary() for p in self._pushes]
        rec = [p["recovery_s"] for p in pushes]
        peaks = [p["z_peak"] for p in pushes]
        return {
            "pushes": pushes,
            "push_recovery_s_max": None if any(r is None for r in rec) else max(rec),
            "push_z_peak_max": None if any(v is None for v in peaks) else max(peaks),
        }


def pushes_term(spec: PushesSpec, context: MetricContext) -> Pushes | None:
    """The term of a run with pushes (None without)."""
    return Pushes(spec, context) if context.pushes else None


register("metric", "pushes", PushesSpec, pushes_term, summary="recovery of ||z|| from each push")

__all__ = ["PushWatch", "Pushes", "PushesSpec", "pushes_term"]
