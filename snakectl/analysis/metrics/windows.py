"""The metrics of each row of the reference table, its window ``[t0, t1)``: the largest and final
||z||, the largest position error and the decay rate of ||z|| (the least-squares slope of
-log ||z|| against t, 1/s)."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from snakectl.analysis.metrics.base import (
    Z_FLOOR,
    LineFit,
    MetricContext,
    MetricSpec,
    MetricTerm,
    position_error,
    z_norm_or_nan,
)
from snakectl.core.registry import register


def decay_rate(t: np.ndarray, z_norm: np.ndarray) -> float | None:
    """Least-squares slope of -log ||z|| against t, 1/s (None with fewer than 3 usable samples).

    Samples at the numerical floor (||z|| < 1e-12) are left out.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Instants, s.
    z_norm : ndarray, shape (n,)
        ||z|| at t (-).

    Returns
    -------
    float or None
    """
    ok = z_norm > Z_FLOOR
    if np.count_nonzero(ok) < 3:
        return None
    tt, y = t[ok], -np.log(z_norm[ok])
    A = np.stack([tt, np.ones_like(tt)], axis=1)
    slope = np.linalg.lstsq(A, y, rcond=None)[0][0]
    return float(slope)


class Window:
    """The running metrics of one table row, [t0, t1) (s)."""

    def __init__(self, t0: float, t1: float):
        self.t0, self.t1 = float(t0), float(t1)
        self.seen = False
        self.z_max = None
        self.z_final = None
        self.pos_max = -np.inf
        self.fit = LineFit()

    def add(self, t, zn, finite, pos) -> None:
        """Fold in the samples at t (s) of ||z|| (zn, finite where ``finite``) and the position
        error (pos, m) that fall in the window."""
        sel = (t >= self.t0) & (t < self.t1)
        if not np.any(sel):
            return
        self.seen = True
        self.pos_max = max(self.pos_max, float(pos[sel].max()))
        selz = sel & finite
        if np.any(selz):
            z = zn[selz]
            self.z_max = float(z.max()) if self.z_max is None else max(self.z_max, float(z.max()))
            self.z_final = float(z[-1])
            ok = z > Z_FLOOR
            self.fit.add(t[selz][ok], -np.log(z[ok]))

    def summary(self) -> dict:
        """The window's entry of ``metrics.windows``."""
        return {
            "t0": self.t0,
            "t1": self.t1,
            "z_norm_max": self.z_max,
            "z_norm_final": self.z_final,
            "position_error_max_m": self.pos_max,
            "z_decay_rate": self.fit.slope() if self.z_max is not None else None,
        }


class WindowsSpec(MetricSpec):
    """The metrics of each row of the reference table."""

    type: Literal["windows"] = "windows"
    """``windows``: per row reached, ``t0``, ``t1``, ``z_norm_max``, ``z_norm_final``,
    ``position_error_max_m``, ``z_decay_rate``."""

    lists: ClassVar[tuple[str, ...]] = ("windows",)


class Windows(MetricTerm):
    """``windows``: one entry per row the run reached (:meth:`Window.summary`), in the table's
    order; the decay rates equal the least-squares fit over the whole window to rounding."""

    def __init__(self, spec: WindowsSpec | None = None, context: MetricContext | None = None):
        rows = () if context is None else context.rows
        self.windows = [Window(a, b) for a, b in rows]

    def add(self, chunk) -> None:
        zn = z_norm_or_nan(chunk)
        finite = np.isfinite(zn)
        pos = position_error(chunk)
        for w in self.windows:
            w.add(chunk.t, zn, finite, pos)

    def result(self) -> dict:
        return {"windows": [w.summary() for w in self.windows if w.seen]}


register("metric", "windows", WindowsSpec, Windows, summary="the metrics of each row of the reference table")

__all__ = ["Window", "Windows", "WindowsSpec", "decay_rate"]
