"""The run's clock against the unscaled table's (paper) time under a per-row slow-down, and the
reference read through it.

A run slowed down by s(t) follows the paper's reference on the clock tau(t) with
dtau/dt = r(t) = 1 / s(t): g_r(tau(t)), eta_r(tau(t)), and the rates v_r and eta_r_dot times r(t).
A driftless closed loop whose law is homogeneous of degree one in (gains, v_r, eta_r_dot), as the
kinematic TF loop is, with the gains also times r(t), is then dX/dt = r(t) F(X, tau(t)): the
unscaled closed loop X(tau) read at tau(t), exactly, however r varies.

Each row has its own s. Where s changes from one row to the next, r either steps at the boundary
(``ramp_s = 0``) or passes from one row's r to the next's along a quintic smoothstep of run
time, r(t) = r_a + (r_b - r_a) w(u), u = (t - t_a) / T, w = 6 u^5 - 15 u^4 + 10 u^3, so that r is
twice differentiable and the joint-rate command, about r times the unscaled one, does not step.
The ramp covers ``ramp_s`` of paper time, T = 2 ramp_s / (r_a + r_b) of run time (the mean of w
is 1/2), and lies in the faster of the two rows, next to the boundary's blend window (or the
boundary), so that the step or blend of v_r is taken at the slower s. tau(t) is the closed form
tau_a + T (r_a u + (r_b - r_a) W(u)), W = u^6 - 3 u^5 + 5/2 u^4.
"""

from __future__ import annotations

import numpy as np

from snakectl.reference.table import Reference, ReferenceSamples


def _w(u):
    """The quintic smoothstep and its integral from 0."""
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u)), u**4 * (2.5 + u * (-3.0 + u))


class RunClock:
    """The map between a run's time t and the unscaled table's (paper) time tau.

    Parameters
    ----------
    rows : sequence of (t0, t1)
        The unscaled rows, s of paper time.
    scales : sequence of float
        The slow-down s of each row.
    ramp_s : float
        Paper seconds over which s passes from one row's to the next's (0: it steps at the
        boundary).
    blend_s : float
        Width of the reference's blend windows, paper s (the ramps sit beside them).

    Attributes
    ----------
    tau_knots, t_knots : ndarray
        The clock's pieces' ends in paper and run time, s: the row boundaries and each ramp's
        ends.
    scales : ndarray
        Per row, its s.
    """

    def __init__(self, rows, scales, ramp_s: float = 0.0, blend_s: float = 0.0):
        self.scales = np.asarray(scales, dtype=float)
        self.ramp_s = float(ramp_s)
        row_tau = [rows[0][0]] + [r[1] for r in rows]
        # pieces (tau0, tau1, s0, s1): constant where s0 == s1
        cuts = {k: [row_tau[k], row_tau[k + 1]] for k in range(len(rows))}
        ramps = []
        if ramp_s > 0.0:
            h = 0.5 * blend_s
            need = [h * ((k > 0) + (k < len(rows) - 1)) for k in range(len(rows))]
            for k in range(len(rows) - 1):
                sa, sb = self.scales[k], self.scales[k + 1]
                if sa == sb:
                    continue
                b = row_tau[k + 1]
                span = (b - h - ramp_s, b - h) if sa < sb else (b + h, b + h + ramp_s)
                ramps.append((*span, sa, sb))
                need[k if sa < sb else k + 1] += ramp_s
            for k, (a, b) in enumerate(rows):
                if need[k] > (b - a) + 1e-12:
                    raise ValueError(
                        f"row {k} ({a:g} - {b:g} s) is {b - a:g} s long, but its ramps of the slow-down "
                        f"and halves of blend windows need {need[k]:g} s"
                    )
        pieces = []
        for k in range(len(rows)):
            a, b = cuts[k]
            inner = sorted(r for r in ramps if a - 1e-12 <= r[0] and r[1] <= b + 1e-12)
            # the blend half before a ramp at the row's start runs at the previous row's (slower)
            # s, the one after a ramp at its end at the next row's
            at, cur = a, self.scales[k]
            if inner and k > 0 and inner[0][2] == self.scales[k - 1] and inner[0][3] == self.scales[k]:
                cur = self.scales[k - 1]
            for r0, r1, sa, sb in inner:
                if r0 > at:
                    pieces.append((at, r0, cur, cur))
                pieces.append((r0, r1, sa, sb))
                at, cur = r1, sb
            if b > at:
                pieces.append((at, b, cur, cur))
        tau = [pieces[0][0]] + [p[1] for p in pieces]
        t = [0.0]
        for a, b, sa, sb in pieces:
            # a constant piece keeps the products (b - a) x s of a step schedule
            t.append(t[-1] + ((b - a) * sa if sa == sb else 2.0 * (b - a) / (1.0 / sa + 1.0 / sb)))
        self.tau_knots = np.asarray(tau, dtype=float)
        self.t_knots = np.asarray(t, dtype=float)
        self._s0 = np.array([p[2] for p in pieces])
        self._s1 = np.array([p[3] for p in pieces])
        self._ramp = self._s0 != self._s1
        self._row_knots = np.searchsorted(self.tau_knots, row_tau)

    @property
    def uniform(self) -> bool:
        """Whether every row has the same slow-down."""
        return bool(np.all(self.scales == self.scales[0]))

    @property
    def ramps(self) -> np.ndarray:
        """The ramps' (t start, t end) in run time, s, shape (m, 2)."""
        j = np.flatnonzero(self._ramp)
        return np.stack([self.t_knots[j], self.t_knots[j + 1]], axis=1)

    @property
    def row_times(self) -> np.ndarray:
        """The rows' boundaries in run time, s (first 0, last the table's end)."""
        return self.t_knots[self._row_knots]

    def _piece(self, t, limit="right"):
        side = "right" if limit == "right" else "left"
        return np.clip(np.searchsorted(self.t_knots, t, side=side) - 1, 0, len(self._s0) - 1)

    def paper_time(self, t):
        """tau(t), s (a uniform s: t / s exactly)."""
        t = np.asarray(t, dtype=float)
        if self.uniform:
            return t / self.scales[0]
        j = self._piece(t)
        dt = t - self.t_knots[j]
        tau = self.tau_knots[j] + dt / self._s0[j]
        if np.any(self._ramp[j]):
            ra, rb = 1.0 / self._s0[j], 1.0 / self._s1[j]
            T = self.t_knots[j + 1] - self.t_knots[j]
            _, W = _w(np.clip(dt / T, 0.0, 1.0))
            # past a ramp that ends the clock, the rate it ends at holds
            inside = T * (ra * np.minimum(dt, T) / T + (rb - ra) * W)
            ramped = self.tau_knots[j] + inside + rb * np.maximum(dt - T, 0.0)
            tau = np.where(self._ramp[j], ramped, tau)
        return tau

    def scale(self, t, limit="right"):
        """s(t) = dt / dtau at run time t; where s steps, the row that starts there
        (``limit="left"``: the one that ends there)."""
        t = np.asarray(t, dtype=float)
        if self.uniform:
            return np.full(t.shape, self.scales[0])
        j = self._piece(t, limit)
        s = self._s0[j]
        if np.any(self._ramp[j]):
            ra, rb = 1.0 / self._s0[j], 1.0 / self._s1[j]
            T = self.t_knots[j + 1] - self.t_knots[j]
            w, _ = _w(np.clip((t - self.t_knots[j]) / T, 0.0, 1.0))
            s = np.where(self._ramp[j], 1.0 / (ra + (rb - ra) * w), s)
        return s

    def run_time(self, tau):
        """t(tau), s (a uniform s: tau x s exactly; inside a ramp by bisection on the closed form,
        to rounding)."""
        tau = np.asarray(tau, dtype=float)
        if self.uniform:
            return tau * self.scales[0]
        j = np.clip(np.searchsorted(self.tau_knots, tau, side="right") - 1, 0, len(self._s0) - 1)
        t = self.t_knots[j] + (tau - self.tau_knots[j]) * self._s0[j]
        if np.any(self._ramp[j]):
            lo, hi = self.t_knots[j].copy(), self.t_knots[j + 1].copy()
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                below = self.paper_time(mid) < tau
                lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
            t = np.where(self._ramp[j], 0.5 * (lo + hi), t)
            t = np.where(tau == self.tau_knots[j], self.t_knots[j], t)
        return t

    def table(self, per_ramp: int = 32) -> tuple[np.ndarray, np.ndarray]:
        """(t, tau) at the knots and ``per_ramp`` points inside each ramp: the clock as a table
        that linear interpolation reads to well under a control period."""
        t = [self.t_knots]
        for a, b in self.ramps:
            t.append(np.linspace(a, b, per_ramp + 2)[1:-1])
        t = np.sort(np.concatenate(t))
        tau = self.paper_time(t)
        tau[np.searchsorted(t, self.t_knots)] = self.tau_knots
        return t, tau


class PiecewiseClock:
    """A clock whose rate r = dtau/dt = 1 / s is linear in run time between knots: the clock an
    online governor builds period by period (:mod:`snakectl.sim.governor`), and, from its
    knots, the same clock again for the run that records it.

    Between knots t_j and t_{j+1} (T = t_{j+1} - t_j), r(t) = r_j + (r_{j+1} - r_j) u with
    u = (t - t_j) / T, and tau(t) = tau_j + T (r_j u + (r_{j+1} - r_j) u^2 / 2): r is continuous
    (the joint-rate command, about r times the unscaled one, does not step) and tau exact.
    Past the last knot, r holds its last value.

    Parameters
    ----------
    rows : sequence of (t0, t1)
        The unscaled rows, paper s (for :attr:`row_times`).
    s0 : float
        The slow-down at t = 0.
    """

    def __init__(self, rows, s0: float):
        self._rows_tau = np.asarray([rows[0][0]] + [r[1] for r in rows], dtype=float)
        self._t = [0.0]
        self._tau = [float(self._rows_tau[0])]
        self._r = [1.0 / float(s0)]
        self._arrays()

    def _arrays(self):
        self.t_knots = np.asarray(self._t)
        self.tau_knots = np.asarray(self._tau)
        self._rk = np.asarray(self._r)

    @classmethod
    def from_knots(cls, rows, t, s) -> PiecewiseClock:
        """The clock through knots (t_j s, s_j) (t_0 = 0), built as :meth:`append` builds it."""
        clock = cls(rows, s[0])
        for t1, s1 in zip(t[1:], s[1:], strict=True):
            clock.append(t1, s1)
        return clock

    def append(self, t_next: float, s_next: float) -> None:
        """Extend the clock to run time ``t_next`` s, where the slow-down is ``s_next``."""
        T = t_next - self._t[-1]
        if not T > 0.0:
            raise ValueError(f"a knot at t = {t_next} does not follow the last one ({self._t[-1]})")
        r1 = 1.0 / float(s_next)
        self._tau.append(self._tau[-1] + 0.5 * T * (self._r[-1] + r1))
        self._t.append(float(t_next))
        self._r.append(r1)
        self._arrays()

    @property
    def uniform(self) -> bool:
        """False: the slow-down varies."""
        return False

    @property
    def scales(self) -> np.ndarray:
        """The slow-down at each knot."""
        return 1.0 / self._rk

    @property
    def ramps(self) -> np.ndarray:
        """No ramps of :class:`RunClock`'s kind: shape (0, 2)."""
        return np.empty((0, 2))

    def _piece(self, t):
        j = np.clip(np.searchsorted(self.t_knots, t, side="right") - 1, 0, None)
        last = len(self._t) - 1
        inside = j < last
        jj = np.minimum(j, max(last - 1, 0))
        return j, jj, inside

    def paper_time(self, t):
        """tau(t), s."""
        t = np.asarray(t, dtype=float)
        j, jj, inside = self._piece(t)
        d = t - self.t_knots[j]
        r0 = self._rk[j]
        if len(self._t) < 2:
            return self.tau_knots[j] + r0 * d
        T = self.t_knots[jj + 1] - self.t_knots[jj]
        slope = np.where(inside, (self._rk[jj + 1] - self._rk[jj]) / T, 0.0)
        return self.tau_knots[j] + d * (r0 + 0.5 * slope * d)

    def scale(self, t, limit="right"):
        """s(t), continuous (``limit`` is accepted for :class:`RunClock`'s interface)."""
        t = np.asarray(t, dtype=float)
        j, jj, inside = self._piece(t)
        if len(self._t) < 2:
            return 1.0 / self._rk[j]
        T = self.t_knots[jj + 1] - self.t_knots[jj]
        slope = np.where(inside, (self._rk[jj + 1] - self._rk[jj]) / T, 0.0)
        return 1.0 / (self._rk[j] + slope * (t - self.t_knots[j]))

    def run_time(self, tau):
        """t(tau), s: each piece's quadratic solved in its stable form."""
        tau = np.asarray(tau, dtype=float)
        last = len(self._t) - 1
        j = np.clip(np.searchsorted(self.tau_knots, tau, side="right") - 1, 0, None)
        jj = np.minimum(j, max(last - 1, 0))
        q = tau - self.tau_knots[j]
        r0 = self._rk[j]
        if last < 1:
            return self.t_knots[j] + q / r0
        T = self.t_knots[jj + 1] - self.t_knots[jj]
        a = np.where(j < last, 0.5 * (self._rk[jj + 1] - self._rk[jj]) / T, 0.0)
        return self.t_knots[j] + 2.0 * q / (r0 + np.sqrt(np.maximum(r0 * r0 + 4.0 * a * q, 0.0)))

    @property
    def row_times(self) -> np.ndarray:
        """The rows' boundaries in run time, s."""
        out = self.run_time(self._rows_tau)
        out[0] = 0.0
        return out

    def table(self, per_ramp: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(t, tau) at the knots (``per_ramp``: for :class:`RunClock`'s interface)."""
        return self.t_knots.copy(), self.tau_knots.copy()


class ClockedReference:
    """A reference on the unscaled table's time read on a run's clock (:class:`RunClock`).

    Parameters
    ----------
    reference : Reference
        The unscaled reference (paper time), with its blends.
    clock : RunClock or PiecewiseClock
    s_first : float
        The slow-down the controller was built for (the first row's): the samples' ``ratio``
        is s(t) / s_first, the factor the controller's gains are divided by.
    """

    def __init__(self, reference: Reference, clock: RunClock, s_first: float):
        self.paper = reference
        self.clock = clock
        self.s_first = float(s_first)

    @property
    def end_time(self) -> float:
        """End of the last row, run time, s."""
        return float(self.clock.row_times[-1])

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior row boundaries, run time, s."""
        return self.clock.row_times[1:-1]

    @property
    def conditioned(self) -> bool:
        """Whether any row boundary is blended."""
        return self.paper.conditioned

    def row_of(self, t, limit="right"):
        """Index of the row holding at each run time t (:meth:`Reference.row_of`)."""
        return self.paper.row_of(self.clock.paper_time(t), limit)

    def shape(self, t, limit="right"):
        """eta_r and its rate (1/s of run time) at run times t."""
        eta, eta_dot = self.paper.shape(self.clock.paper_time(t), limit)
        return eta, eta_dot / np.asarray(self.clock.scale(t, limit))[..., None]

    def sample(self, t, limit="right") -> ReferenceSamples:
        """The reference on an increasing run-time grid starting at 0 (:meth:`Reference.sample`)."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size == 0 or t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("sample times must be increasing and start at 0")
        return self.stream(limit).sample(t)

    def stream(self, limit="right") -> ClockedStream:
        """A sampler of consecutive run-time grids (:meth:`Reference.stream`)."""
        return ClockedStream(self, limit)


class ClockedStream:
    """Samples a :class:`ClockedReference` on consecutive run-time grids: the paper reference's
    stream on tau(t), its rates divided by s(t), and the gains' ``ratio`` s(t) / s_first."""

    def __init__(self, reference: ClockedReference, limit: str = "right"):
        self.reference = reference
        self.limit = limit
        self._paper = reference.paper.stream(limit)

    def sample(self, t) -> ReferenceSamples:
        """The reference at run times t, increasing, after those of the previous call."""
        t = np.asarray(t, dtype=float)
        clock = self.reference.clock
        p = self._paper.sample(clock.paper_time(t))
        s = np.asarray(clock.scale(t, self.limit))
        return ReferenceSamples(
            t=t,
            g_r=p.g_r,
            v_r=p.v_r / s[:, None],
            eta_r=p.eta_r,
            eta_r_dot=p.eta_r_dot / s[:, None],
            row=p.row,
            ratio=s / self.reference.s_first,
        )


__all__ = ["ClockedReference", "ClockedStream", "PiecewiseClock", "RunClock"]
