"""Reference motion: a piecewise-linear table of v_r(t), the frame g_r, and eta_r of (36).

Each row of the table holds on ``[t0, t1)`` and gives the reference body velocity
``v_r(t) = v + dv_dt (t - t0)`` (m/s, m/s, rad/s); this is enough to write the table of
Section V exactly. The frame obeys ``g_r_dot = X(g_r) v_r``: its angle is a quadratic in t per
row, integrated exactly, and its position is integrated by 5-point Gauss-Legendre quadrature on
every sample interval (split at row boundaries), whose error on these analytic integrands is at
rounding level for sample intervals of a few milliseconds.

The reference shape follows (36) with the regularisation of Section V::

    rho   = L theta_r_dot v_r1 / (v_r1^2 + beta)
    eta_r = (tan gamma* + rho / cos gamma*, -tan gamma* + rho / cos gamma*)

where L is the snake's link length (the paper's L = 1 m): the L-snake is the paper's under the
dilation (x, y) -> (L x, L y) (:mod:`snakectl.kinematics.snake`), which divides v_r1 by L and
keeps theta_r_dot, so the curvature theta_r_dot / v_r1 that the shape must follow is measured in
units of 1 / L.

and ``eta_r_dot`` is its exact derivative inside a row (eta_r jumps where v_r does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(5)


@dataclass(frozen=True)
class Segment:
    """One row of the reference table.

    Attributes
    ----------
    t0, t1 : float
        Start and end time, s.
    v : tuple of float
        v_r at t0 (m/s, m/s, rad/s).
    dv_dt : tuple of float
        Slope of v_r on the row (m/s^2, m/s^2, rad/s^2).
    beta : float or None
        Regularisation of (36) on this row, (m/s)^2; None: the reference's.
    scale : float
        The slow-down s this row was built with from the unscaled table (1: none); the blends
        are shaped in the unscaled table's time.
    """

    t0: float
    t1: float
    v: tuple[float, float, float]
    dv_dt: tuple[float, float, float] = (0.0, 0.0, 0.0)
    beta: float | None = None
    scale: float = 1.0


@dataclass(frozen=True)
class ReferenceSamples:
    """The reference sampled on a time grid; arrays indexed by sample.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times, s.
    g_r : ndarray, shape (n, 3)
        Reference frame (m, m, rad).
    v_r : ndarray, shape (n, 3)
        Body velocity (m/s, m/s, rad/s).
    eta_r, eta_r_dot : ndarray, shape (n, 2)
        Reference shape and its rate (1/s).
    row : ndarray, shape (n,)
        Index of the table row each sample falls in.
    ratio : ndarray, shape (n,), or None
        On a clock whose slow-down varies (:mod:`snakectl.reference.clock`): s(t) / s_first, the
        factor the controller's rate gains (1/s) are divided by at each sample; None: 1 throughout.
    """

    t: np.ndarray
    g_r: np.ndarray
    v_r: np.ndarray
    eta_r: np.ndarray
    eta_r_dot: np.ndarray
    row: np.ndarray
    ratio: np.ndarray | None = None

    @property
    def phi_r(self) -> np.ndarray:
        """Reference joint angles 2 atan(eta_r), shape (n, 2), rad."""
        return 2.0 * np.arctan(self.eta_r)

    def take(self, index) -> ReferenceSamples:
        """The samples at ``index`` (a slice or an index array)."""
        return ReferenceSamples(
            t=self.t[index],
            g_r=self.g_r[index],
            v_r=self.v_r[index],
            eta_r=self.eta_r[index],
            eta_r_dot=self.eta_r_dot[index],
            row=self.row[index],
            ratio=None if self.ratio is None else self.ratio[index],
        )


class Reference:
    """A piecewise-linear velocity table with the reference shape of (36).

    Parameters
    ----------
    segments : sequence of Segment
        Contiguous rows starting at t = 0.
    gamma : float
        gamma*, rad.
    beta : float
        Regularisation of theta_r_dot / v_r1, (m/s)^2.
    g0 : array_like, shape (3,)
        g_r(0) (m, m, rad).
    link_length : float
        L of the snake the shape is for, m (that of the controller's model).
    blends : sequence of (float, float), optional
        Reference conditioning: per interior row boundary b, the half-widths (h_left, h_right) s
        of a window [b - h_left, b + h_right] over which v_r passes smoothly from the row before
        to the row after, and eta_r from the one row's shape to the other's (each row's formula
        continued across b, mixed by a smoothstep); (0, 0): the step is kept. The windows must
        not overlap. None: no conditioning (the unconditioned numbers, bit for bit).
    blend_order : {1, 2}
        Continuity of the blends: C1 (the cubic smoothstep 3 s^2 - 2 s^3) or C2 (the quintic
        6 s^5 - 15 s^4 + 10 s^3).
    """

    def __init__(
        self, segments, gamma, beta, g0=(0.0, 0.0, 0.0), link_length=1.0, blends=None, blend_order=2
    ):
        if not segments:
            raise ValueError("the reference table has no rows")
        t = 0.0
        for k, s in enumerate(segments):
            if abs(s.t0 - t) > 1e-12:
                raise ValueError(f"row {k} starts at t0={s.t0} but the previous row ends at {t}")
            if not s.t1 > s.t0:
                raise ValueError(f"row {k} has t1={s.t1} <= t0={s.t0}")
            t = s.t1
        if not beta > 0.0:
            raise ValueError(f"beta must be positive, got {beta}")
        for k, s in enumerate(segments):
            if s.beta is not None and not s.beta > 0.0:
                raise ValueError(f"row {k} has beta={s.beta}, which must be positive")
            if not s.scale > 0.0:
                raise ValueError(f"row {k} has scale={s.scale}, which must be positive")
        self.segments = tuple(segments)
        self.gamma = float(gamma)
        self.beta = float(beta)
        if not link_length > 0.0:
            raise ValueError(f"link_length must be positive, got {link_length}")
        self.link_length = float(link_length)
        self.g0 = np.asarray(g0, dtype=float)
        self._t0 = np.array([s.t0 for s in segments])
        self._v = np.array([s.v for s in segments], dtype=float)
        self._dv = np.array([s.dv_dt for s in segments], dtype=float)
        self._beta = np.array([self.beta if s.beta is None else s.beta for s in segments], dtype=float)
        self._scale = np.array([s.scale for s in segments], dtype=float)
        # theta_r at each row start, exact
        dur = np.array([s.t1 - s.t0 for s in segments])
        dth = self._v[:, 2] * dur + 0.5 * self._dv[:, 2] * dur**2
        self._theta_start = self.g0[2] + np.concatenate([[0.0], np.cumsum(dth)[:-1]])
        if blend_order not in (1, 2):
            raise ValueError(f"blend_order must be 1 or 2, got {blend_order}")
        self.blend_order = int(blend_order)
        self._win = self._windows(blends)
        if self._win.size:
            # theta_r with the blends: each window changes the heading by D_j from then on
            a, c = self._win[:, 0], self._win[:, 1]
            D = self._blend_turn(np.arange(len(a)), c) - (self._theta_rows(c) - self._theta_rows(a))
            self._turn_before = np.concatenate([[0.0], np.cumsum(D)])

    @property
    def end_time(self) -> float:
        """End of the last row, s."""
        return self.segments[-1].t1

    def _windows(self, blends) -> np.ndarray:
        """The blend windows (a, c, left row, right row), shape (m, 4), in time order."""
        if blends is None:
            return np.empty((0, 4))
        blends = list(blends)
        if len(blends) != len(self.segments) - 1:
            raise ValueError(f"{len(blends)} blends for {len(self.segments) - 1} row boundaries")
        out, end = [], 0.0
        for k, (hl, hr) in enumerate(blends):
            if hl < 0.0 or hr < 0.0:
                raise ValueError(f"boundary {k} has a negative blend half-width")
            if hl == 0.0 and hr == 0.0:
                continue
            b = self.segments[k + 1].t0
            a, c = b - hl, b + hr
            if not (a >= end - 1e-12 and c <= self.segments[k + 1].t1 + 1e-12 and hl > 0 and hr > 0):
                raise ValueError(
                    f"the blend at boundary {k} (t = {b:g} s) overlaps a row end or another blend"
                )
            out.append((a, c, k, k + 1))
            end = c
        return np.asarray(out, dtype=float).reshape(-1, 4)

    @property
    def conditioned(self) -> bool:
        """Whether any row boundary is blended."""
        return bool(self._win.size)

    @property
    def knots(self) -> np.ndarray:
        """Where v_r is not smooth: the row boundaries, and with blends the window edges, s
        (the position quadrature splits its intervals there)."""
        if not self._win.size:
            return self.breakpoints
        return np.union1d(self.breakpoints, self._win[:, :2].ravel())

    def _window_of(self, t):
        """Index of the blend window each t falls in (a <= t < c), or -1."""
        t = np.asarray(t, dtype=float)
        if not self._win.size:
            return np.full(t.shape, -1)
        j = np.searchsorted(self._win[:, 0], t, side="right") - 1
        inside = (j >= 0) & (t < self._win[np.clip(j, 0, None), 1])
        return np.where(inside, j, -1)

    def _smoothstep(self, sig):
        """w(sig) and dw/dsig of the blend order."""
        if self.blend_order == 1:
            return sig * sig * (3.0 - 2.0 * sig), 6.0 * sig * (1.0 - sig)
        return sig**3 * (10.0 + sig * (-15.0 + 6.0 * sig)), 30.0 * sig**2 * (1.0 - sig) ** 2

    def _rows_v(self, k, t):
        """Row k's v_r formula at t (continued outside the row), shape (..., 3)."""
        return self._v[k] + self._dv[k] * (np.asarray(t, float) - self._t0[k])[..., None]

    def _theta_rows(self, t):
        """theta_r(t) of the unconditioned table, rad."""
        k = self.row_of(t)
        tau = np.asarray(t, float) - self._t0[k]
        return self._theta_start[k] + self._v[k, 2] * tau + 0.5 * self._dv[k, 2] * tau**2

    def _blend_frame(self, j, t):
        """Where t sits in window j, blended in the unscaled table's time: the smoothstep w and
        dw/dt; the times t_l, t_r at which the left and right rows' formulas are read (each row's
        clock continued across the boundary b) and the ratios r = s_row / s of the side t is on.

        With one s on both sides this is the plain blend of the two rows' run-time formulas; where
        s changes at b, each side runs the unscaled blend on its own clock, so that the gains the
        controller switches at b match the reference on both sides."""
        a = self._win[j, 0]
        kl, kr = self._win[j, 2].astype(int), self._win[j, 3].astype(int)
        b = self._t0[kr]
        sl, sr = self._scale[kl], self._scale[kr]
        t = np.asarray(t, float)
        side = np.where(t < b, sl, sr)
        hp = (b - a) / sl  # half-width in the unscaled table's time
        delta = (t - b) / side
        w, dw = self._smoothstep(0.5 + delta / (2.0 * hp))
        return w, dw / (2.0 * hp * side), kl, kr, b + delta * sl, b + delta * sr, sl / side, sr / side

    def _blend_v(self, j, t):
        """v_r and its slope inside window j at t."""
        w, dwdt, kl, kr, tl, tr, rl, rr = self._blend_frame(j, t)
        vl, vr = rl[..., None] * self._rows_v(kl, tl), rr[..., None] * self._rows_v(kr, tr)
        v = vl + w[..., None] * (vr - vl)
        slope = (
            (rl**2)[..., None] * self._dv[kl]
            + w[..., None] * ((rr**2)[..., None] * self._dv[kr] - (rl**2)[..., None] * self._dv[kl])
            + dwdt[..., None] * (vr - vl)
        )
        return v, slope

    def _blend_turn(self, j, t):
        """The heading change from window j's start to t inside it (exact: 6-point Gauss-Legendre
        on each side of the row boundary, on polynomials of degree at most 6), rad."""
        j = np.asarray(j)
        a = self._win[j, 0]
        b = self._t0[self._win[j, 3].astype(int)]
        t = np.asarray(t, float)
        x, wts = np.polynomial.legendre.leggauss(6)

        def integral(lo, hi):
            half = 0.5 * (hi - lo)
            nodes = (lo + half)[..., None] + half[..., None] * x
            v, _ = self._blend_v(np.broadcast_to(j[..., None], nodes.shape), nodes)
            return half * (v[..., 2] @ wts)

        b = np.broadcast_to(b, t.shape)  # the heading's rate steps at b when s does: one rule each side
        return integral(a, np.minimum(t, b)) + integral(b, np.maximum(t, b))

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior row boundaries, s."""
        return np.array([s.t0 for s in self.segments[1:]])

    def row_of(self, t, limit="right"):
        """Index of the row holding at each t.

        Rows are right-open, so at a boundary the next row holds (``limit="right"``);
        ``limit="left"`` gives the row that ends there (the left limit). Times past the end
        belong to the last row.
        """
        t = np.asarray(t, dtype=float)
        side = "right" if limit == "right" else "left"
        return np.clip(np.searchsorted(self._t0, t, side=side) - 1, 0, len(self.segments) - 1)

    def velocity(self, t, limit="right"):
        """v_r(t) and its slope, shape (..., 3) each (``limit``: see :meth:`row_of`)."""
        k = self.row_of(t, limit)
        tau = np.asarray(t, float) - self._t0[k]
        v, dv = self._v[k] + self._dv[k] * tau[..., None], self._dv[k]
        if self._win.size:
            j = self._window_of(t)
            inside = j >= 0
            if np.any(inside):
                v, dv = v.copy(), np.array(np.broadcast_to(dv, v.shape))
                v[inside], dv[inside] = self._blend_v(j[inside], np.asarray(t, float)[inside])
        return v, dv

    def theta(self, t):
        """theta_r(t), exact, rad."""
        th = self._theta_rows(t)
        if self._win.size:
            t = np.asarray(t, float)
            j = self._window_of(t)
            done = np.searchsorted(self._win[:, 1], t, side="right")  # windows ended by t
            th = th + self._turn_before[done]
            inside = j >= 0
            if np.any(inside):
                ji, ti = j[inside], t[inside]
                th = np.array(th, dtype=float)
                th[inside] = (
                    self._theta_rows(self._win[ji, 0]) + self._turn_before[ji] + self._blend_turn(ji, ti)
                )
        return th

    def shape(self, t, limit="right"):
        """eta_r(t) and eta_r_dot(t), shape (..., 2) each (``limit``: see :meth:`row_of`).

        Inside a blend window, the two rows' shapes (each row's (36) continued across the
        boundary) mixed by the smoothstep w: (1 - w) eta_left + w eta_right, with its exact rate."""
        eta, eta_dot = self._rows_shape(self.row_of(t, limit), t)
        if self._win.size:
            j = self._window_of(t)
            inside = j >= 0
            if np.any(inside):
                ji, ti = j[inside], np.asarray(t, float)[inside]
                w, dwdt, kl, kr, tl, tr, rl, rr = self._blend_frame(ji, ti)
                el, edl = self._rows_shape(kl, tl)
                er, edr = self._rows_shape(kr, tr)
                eta, eta_dot = eta.copy(), eta_dot.copy()
                eta[inside] = el + w[:, None] * (er - el)
                eta_dot[inside] = (
                    rl[:, None] * edl
                    + w[:, None] * (rr[:, None] * edr - rl[:, None] * edl)
                    + dwdt[:, None] * (er - el)
                )
        return eta, eta_dot

    def _rows_shape(self, k, t):
        """(36) with row k's v_r formula at t: eta_r and its rate, shape (..., 2) each."""
        tau = np.asarray(t, float) - self._t0[k]
        v, dv = self._v[k] + self._dv[k] * tau[..., None], self._dv[k]
        u, w = v[..., 0], v[..., 2]
        du, dw = dv[..., 0], dv[..., 2]
        den = u * u + self._beta[k]
        L = self.link_length
        rho = L * (w * u / den)
        rho_dot = L * ((dw * u + w * du) / den - w * u * 2.0 * u * du / den**2)
        tg = math.tan(self.gamma)
        cg = math.cos(self.gamma)
        eta = np.stack([tg + rho / cg, -tg + rho / cg], axis=-1)
        eta_dot = np.stack([rho_dot / cg, rho_dot / cg], axis=-1)
        return eta, eta_dot

    def sample(self, t, limit="right") -> ReferenceSamples:
        """The reference on an increasing time grid starting at 0.

        Parameters
        ----------
        t : array_like, shape (n,)
            Increasing times, s, with t[0] = 0.
        limit : {"right", "left"}
            Which side of a row boundary v_r, eta_r and eta_r_dot are taken from (g_r is
            continuous). An integrator stage that ends a step exactly at a boundary needs the
            left limit.

        Returns
        -------
        ReferenceSamples
        """
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size == 0 or t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("sample times must be increasing and start at 0")
        return self.stream(limit).sample(t)

    def stream(self, limit="right") -> ReferenceStream:
        """A sampler of consecutive time grids: the chunks of a long run, in order, with the
        numbers one :meth:`sample` of their concatenation would give (``limit``: see
        :meth:`sample`)."""
        return ReferenceStream(self, limit)

    def _increments(self, knots):
        """The position change over each knot interval, by Gauss-Legendre quadrature, m."""
        a, b = knots[:-1], knots[1:]
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        if self._win.size:  # v_r and theta_r where blends apply (knots hold the window edges)
            nodes = mid[:, None] + half[:, None] * _GL_NODES[None, :]
            v, _ = self.velocity(nodes)
            th = self.theta(nodes)
            c, s = np.cos(th), np.sin(th)
            vx = c * v[..., 0] - s * v[..., 1]
            vy = s * v[..., 0] + c * v[..., 1]
            return half * (vx @ _GL_WEIGHTS), half * (vy @ _GL_WEIGHTS)
        # evaluate each sub-interval inside the row its midpoint falls in
        k = self.row_of(mid)
        nodes = mid[:, None] + half[:, None] * _GL_NODES[None, :]
        tau = nodes - self._t0[k][:, None]
        v = self._v[k][:, None, :] + self._dv[k][:, None, :] * tau[..., None]
        th = (
            self._theta_start[k][:, None]
            + self._v[k, 2][:, None] * tau
            + 0.5 * self._dv[k, 2][:, None] * tau**2
        )
        c, s = np.cos(th), np.sin(th)
        vx = c * v[..., 0] - s * v[..., 1]
        vy = s * v[..., 0] + c * v[..., 1]
        return half * (vx @ _GL_WEIGHTS), half * (vy @ _GL_WEIGHTS)


class ReferenceStream:
    """Samples a :class:`Reference` on consecutive time grids (:meth:`Reference.stream`).

    The position g_r integrates v_r from t = 0: each grid continues the running sums of the
    grids before it over the same knots, so that a run sampled chunk by chunk holds, bit for
    bit, the reference of one sample over all its instants, in memory bounded by a chunk.
    """

    def __init__(self, reference: Reference, limit: str = "right"):
        self.reference = reference
        self.limit = limit
        self._t_last = None  # last time sampled, s
        self._sums = None  # running sums of the position increments there (x, y), m

    def sample(self, t) -> ReferenceSamples:
        """The reference at the times t, increasing, after those of the previous call (the first
        call may start at any t >= 0).

        Returns
        -------
        ReferenceSamples
        """
        ref = self.reference
        t = np.asarray(t, dtype=float)
        first = self._t_last is None
        start = 0.0 if first else self._t_last
        if (
            t.ndim != 1
            or t.size == 0
            or t[0] < start
            or (not first and t[0] == start)
            or np.any(np.diff(t) <= 0)
        ):
            raise ValueError("sample times must be increasing and continue after the previous ones")
        bp = ref.knots
        knots = np.union1d(np.concatenate([[start], t]), bp[(bp > start) & (bp < t[-1])])
        dx, dy = ref._increments(knots)
        if first:
            sx = np.concatenate([[0.0], np.cumsum(dx)])
            sy = np.concatenate([[0.0], np.cumsum(dy)])
        else:  # the sums go on in the same order as one cumsum over all knots
            sx = np.cumsum(np.concatenate([[self._sums[0]], dx]))
            sy = np.cumsum(np.concatenate([[self._sums[1]], dy]))
        idx = np.searchsorted(knots, t)
        self._t_last = float(t[-1])
        self._sums = (sx[idx[-1]], sy[idx[-1]])
        g_r = np.stack([ref.g0[0] + sx[idx], ref.g0[1] + sy[idx], ref.theta(t)], axis=1)
        vel, _ = ref.velocity(t, self.limit)
        eta, eta_dot = ref.shape(t, self.limit)
        return ReferenceSamples(
            t=t, g_r=g_r, v_r=vel, eta_r=eta, eta_r_dot=eta_dot, row=ref.row_of(t, self.limit)
        )


def path_deviation(reference: Reference, unconditioned: Reference, duration: float, n: int = 20001) -> dict:
    """How far a conditioned reference's frame g_r moves from the unconditioned one over a run.

    Parameters
    ----------
    reference, unconditioned : Reference
        The same table with and without blends.
    duration : float
        s of run time.
    n : int
        Uniform samples over the run; each blend window adds 64 more.

    Returns
    -------
    dict
        ``g_r_position_deviation_max_m`` (m) and ``g_r_heading_deviation_max_rad`` (rad).
    """
    t = np.linspace(0.0, duration, n)
    win = reference._win
    if win.size:
        dense = np.concatenate([np.linspace(a, c, 64) for a, c in win[:, :2]])
        t = np.union1d(t, dense[(dense >= 0.0) & (dense <= duration)])
    a, b = reference.sample(t).g_r, unconditioned.sample(t).g_r
    return {
        "g_r_position_deviation_max_m": float(np.linalg.norm(a[:, :2] - b[:, :2], axis=1).max()),
        "g_r_heading_deviation_max_rad": float(np.abs(a[:, 2] - b[:, 2]).max()),
    }


def visited_shapes(reference: Reference, duration: float, step: float = 0.25, decimals: int = 3):
    """The distinct reference shapes eta_r a run of the given duration visits.

    Parameters
    ----------
    reference : Reference
    duration : float
        s.
    step : float
        Sampling step inside rows, s; both one-sided limits are taken at every row boundary.
    decimals : int
        Shapes equal after rounding to this many decimals count once.

    Returns
    -------
    times : ndarray, shape (m,)
        The first time each distinct shape is visited, s.
    eta_r : ndarray, shape (m, 2)
    """
    t = np.union1d(np.arange(0.0, duration, step), reference.breakpoints[reference.breakpoints < duration])
    t = np.append(t, duration)
    er_r, _ = reference.shape(t)
    er_l, _ = reference.shape(t, limit="left")
    tt = np.concatenate([t, t])
    er = np.concatenate([er_r, er_l])
    _, first = np.unique(np.round(er, decimals), axis=0, return_index=True)
    order = np.argsort(tt[first], kind="stable")
    idx = first[order]
    return tt[idx], er[idx]


__all__ = ["Reference", "ReferenceSamples", "ReferenceStream", "Segment", "path_deviation", "visited_shapes"]
