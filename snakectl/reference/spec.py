"""Settings of the reference motion: what a scenario's ``reference:`` holds (the table rows;
the generators are in :mod:`snakectl.reference.generators`)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from snakectl.core import registry
from snakectl.core.spec import MAX_TIME_S, Acceleration3, Pose, Spec, Velocity3, bounded
from snakectl.reference.table import Reference, Segment


class RowSpec(Spec):
    """One row of the reference table: v_r(t) = v + dv_dt (t - t0) on [t0, t1)."""

    t0: bounded(0.0, MAX_TIME_S, lo_open=False)
    """Row start, s (the previous row's ``t1``; the first row starts at 0; at most 1e7)."""
    t1: bounded(0.0, MAX_TIME_S)
    """Row end, s (> ``t0``, at most 1e7); the row holds on [t0, t1)."""
    v: Velocity3
    """v_r at t0, ``[m/s, m/s, rad/s]``, each within +-100 (the snake's servos reach 40 rad/s)."""
    dv_dt: Acceleration3 = [0.0, 0.0, 0.0]
    """Slope of v_r over the row, ``[m/s^2, m/s^2, rad/s^2]``, each within +-1000: v_r(t) = v + dv_dt (t -
    t0).
    """


class ReferenceSpecBase(Spec):
    """The reference motion: a table of rows, or a named generator (the scenario schema adds the
    ``generator`` field, a union of the registered generators)."""

    beta: bounded(0.0, 1e4) = 0.01
    """Regularisation of theta_r_dot / v_r1 in (36), (m/s)^2 (0 < beta <= 1e4, the square of the largest
    speed).
    """
    g0: Pose = [0.0, 0.0, 0.0]
    """g_r(0): x m, y m, theta rad, each within +-1e6."""
    table: Annotated[list[RowSpec], Field(min_length=1)] | None = None
    """Rows ``{t0, t1, v, dv_dt}``, contiguous from t = 0 and covering ``duration``; one of ``table`` and
    ``generator``.
    """

    @property
    def rows(self) -> list[RowSpec]:
        """The table, given or generated."""
        if self.table is not None:
            return self.table
        rows = registry.get("generator", self.generator.type).factory(self.generator)
        return [r if isinstance(r, RowSpec) else RowSpec(**r) for r in rows]

    def build(self, gamma: float, time_scale: float = 1.0, link_length: float = 1.0) -> Reference:
        """The reference on the run's time axis: times x s, velocities / s, slopes / s^2 and
        beta / s^2, which traces the same path as the unscaled one.

        Parameters
        ----------
        gamma : float
            gamma*, rad.
        time_scale : float
            The slow-down s >= 1.
        link_length : float
            L of the snake the reference shape eta_r is for, m.
        """
        s = time_scale
        segs = [
            Segment(row.t0 * s, row.t1 * s, tuple(v / s for v in row.v), tuple(a / s**2 for a in row.dv_dt))
            for row in self.rows
        ]
        return Reference(segs, gamma, self.beta / s**2, self.g0, link_length)


__all__ = ["ReferenceSpecBase", "RowSpec"]
