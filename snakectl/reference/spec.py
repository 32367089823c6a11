"""Settings of the reference motion: what a scenario's ``reference:`` holds (the table rows;
the generators are in :mod:`snakectl.reference.generators`)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from snakectl.core import registry
from snakectl.core.spec import MAX_TIME_S, Acceleration3, Pose, Spec, Velocity3, bounded
from snakectl.reference.clock import ClockedReference, RunClock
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
    blend_s: bounded(0.0, MAX_TIME_S, lo_open=False) = 0.0
    """Reference conditioning: the width, s of the unscaled table's time, of a window centred on each
    row boundary over which v_r passes smoothly from one row to the next and eta_r from one row's shape
    to the other's, instead of stepping (0: the steps are kept; at most the shortest row). Read on the
    run's clock like the rest of the reference; the summary reports how far g_r moves from the
    unconditioned path.
    """
    blend_order: Literal["C1", "C2"] = "C2"
    """Continuity of the blends: ``C1`` (cubic smoothstep) or ``C2`` (quintic: v_r and eta_r twice
    differentiable, the joint-rate command once).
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

    def build(self, gamma: float, time_scale=1.0, link_length: float = 1.0, ramp_s: float = 0.0):
        """The reference on the run's time axis, with its blends.

        One slow-down s for the whole run: the table's times x s, velocities / s, slopes / s^2
        and beta / s^2, which traces the same path as the unscaled table (a :class:`Reference`).
        One s per row: the unscaled reference read on the run's clock (a
        :class:`~snakectl.reference.clock.ClockedReference`), with s stepping at the row
        boundaries or, with ``ramp_s``, passing smoothly from one row's to the next's.

        Parameters
        ----------
        gamma : float
            gamma*, rad.
        time_scale : float or sequence of float
            The slow-down s >= 1, or one per row of the table.
        link_length : float
            L of the snake the reference shape eta_r is for, m.
        ramp_s : float
            Paper seconds over which s passes from one row's to the next's (0: a step).
        """
        rows = self.rows
        scales = row_scales(time_scale, len(rows))
        if len(set(scales)) > 1:
            paper = self.build(gamma, 1.0, link_length)
            clock = RunClock([(row.t0, row.t1) for row in rows], scales, ramp_s, self.blend_s)
            return ClockedReference(paper, clock, scales[0])
        s = scales[0]
        segs = []
        for row in rows:
            v, dv = tuple(x / s for x in row.v), tuple(a / s**2 for a in row.dv_dt)
            segs.append(Segment(float(row.t0 * s), float(row.t1 * s), v, dv, beta=self.beta / s**2, scale=s))
        blends = None
        if self.blend_s > 0.0:
            h = 0.5 * self.blend_s * s
            blends = [(h, h)] * (len(rows) - 1)
        order = 1 if self.blend_order == "C1" else 2
        return Reference(
            segs, gamma, self.beta / s**2, self.g0, link_length, blends=blends, blend_order=order
        )

    def unconditioned(self) -> ReferenceSpecBase:
        """The same reference without blends (the path the conditioning is measured against)."""
        return self.model_copy(update={"blend_s": 0.0})


def row_scales(time_scale, n_rows: int) -> list[float]:
    """One slow-down per row from a scenario's ``time_scale`` (a number, or a list of one per row).

    Raises
    ------
    ValueError
        A list whose length is not ``n_rows``.
    """
    if isinstance(time_scale, (int, float)):
        return [float(time_scale)] * n_rows
    scales = [float(s) for s in time_scale]
    if len(scales) != n_rows:
        raise ValueError(f"time_scale has {len(scales)} factors for {n_rows} rows")
    return scales


__all__ = ["ReferenceSpecBase", "RowSpec", "RunClock", "row_scales"]
