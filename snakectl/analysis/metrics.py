"""Summary metrics of a run, computed once here and recorded everywhere from here.

All metrics use every control sample: :class:`OnlineMetrics` folds them in chunk by chunk as
the loop runs, so a long run is summarised without being held in memory. Errors are measured in
the world frame: the position error is the distance from P_c to the reference origin, m; the
heading error is ``theta - theta_r`` folded into (-pi, pi], rad.
"""

from __future__ import annotations

import numpy as np

from snakectl.sim.result import RunResult

#: ||z|| below this is treated as the numerical floor when fitting decay rates.
_Z_FLOOR = 1e-12


def position_error(run: RunResult) -> np.ndarray:
    """|P_c - origin of g_r| per sample, m."""
    return np.linalg.norm(run.g[:, :2] - run.ref.g_r[:, :2], axis=1)


def heading_error(run: RunResult) -> np.ndarray:
    """theta - theta_r folded into (-pi, pi] per sample, rad."""
    d = run.g[:, 2] - run.ref.g_r[:, 2]
    return (d + np.pi) % (2 * np.pi) - np.pi


def decay_rate(t: np.ndarray, z_norm: np.ndarray) -> float | None:
    """Least-squares slope of -log ||z|| against t, 1/s (None with fewer than 3 usable samples).

    Samples at the numerical floor (||z|| < 1e-12) are left out.
    """
    ok = z_norm > _Z_FLOOR
    if np.count_nonzero(ok) < 3:
        return None
    tt, y = t[ok], -np.log(z_norm[ok])
    A = np.stack([tt, np.ones_like(tt)], axis=1)
    slope = np.linalg.lstsq(A, y, rcond=None)[0][0]
    return float(slope)


def breakpoint_jumps(run: RunResult, breakpoints) -> list[dict]:
    """Change of ||z|| across each row boundary reached, against its typical per-sample change.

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
        lo = max(0, k - 51)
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


class _LineFit:
    """Least-squares line y = a t + b, folded in batch by batch (Chan's pairwise update of the
    centred sums), so that a fit over a whole run needs no sample kept."""

    def __init__(self):
        self.n = 0
        self.t_mean = 0.0
        self.y_mean = 0.0
        self.stt = 0.0
        self.sty = 0.0

    def add(self, t: np.ndarray, y: np.ndarray) -> None:
        nb = t.size
        if nb == 0:
            return
        tb, yb = float(t.mean()), float(y.mean())
        dt_, dy_ = t - tb, y - yb
        stt_b, sty_b = float(dt_ @ dt_), float(dt_ @ dy_)
        na = self.n
        n = na + nb
        d_t, d_y = tb - self.t_mean, yb - self.y_mean
        self.stt += stt_b + d_t * d_t * na * nb / n
        self.sty += sty_b + d_t * d_y * na * nb / n
        self.t_mean += d_t * nb / n
        self.y_mean += d_y * nb / n
        self.n = n

    def slope(self) -> float | None:
        return self.sty / self.stt if self.n >= 3 and self.stt > 0.0 else None


class _Window:
    """The running metrics of one table row, [t0, t1)."""

    def __init__(self, t0: float, t1: float):
        self.t0, self.t1 = float(t0), float(t1)
        self.seen = False
        self.z_max = None
        self.z_final = None
        self.pos_max = -np.inf
        self.fit = _LineFit()

    def add(self, t, zn, finite, pos) -> None:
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
            ok = z > _Z_FLOOR
            self.fit.add(t[selz][ok], -np.log(z[ok]))

    def summary(self) -> dict:
        return {
            "t0": self.t0,
            "t1": self.t1,
            "z_norm_max": self.z_max,
            "z_norm_final": self.z_final,
            "position_error_max_m": self.pos_max,
            "z_decay_rate": self.fit.slope() if self.z_max is not None else None,
        }


class _PushWatch:
    """Recovery from one push acting over the control instants ``[t0, t1)``: ||z|| at the last
    instant before it, its peak from t0 on, and how long after t1 it takes to return to (at or
    below) that value; watched until ``t_next`` (the next push's start), after which a push that
    has not recovered stays unrecovered (``recovery_s`` None)."""

    def __init__(self, t0: float, t1: float, t_next: float = np.inf):
        self.t0, self.t1, self.t_next = t0, t1, t_next
        self.z_before = None
        self.z_peak = None
        self.t_recovered = None

    def add(self, t, zn) -> None:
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
        return {
            "t_start_s": self.t0,
            "t_end_s": self.t1,
            "z_before": self.z_before,
            "z_peak": self.z_peak,
            "recovery_s": None if self.t_recovered is None else self.t_recovered - self.t1,
        }


class OnlineMetrics:
    """The ``metrics`` block of ``summary.json``, folded in chunk by chunk.

    A sink of the loops (``on_chunk(k0, chunk)``, :mod:`snakectl.sim.record`): it sees every
    control sample once, in order, and keeps only running extrema, running least-squares sums
    and the last samples before each row boundary, so a run of any length is summarised in
    constant memory. Maxima, minima and final values are those of the whole series exactly;
    the decay rates equal the least-squares fit over the whole window to rounding (about 1e-15
    relative, ``tests/test_metrics_online.py``).

    Parameters
    ----------
    rows : sequence of (t0, t1)
        Rows of the reference table, s.
    ctrl_limit : float, optional
        The joint-rate command limit of a physical plant, rad/s: also gather the command
        statistics of its ``metrics.slip.actuators`` block (:meth:`command_stats`).
    dt : float, optional
        Control period, s: the applied rates' slew is their change per period divided by it (else by
        the samples' time differences).
    pushes : sequence of (t0, t1), optional
        The control instants ``[t0, t1)`` (s) each push acts on: the ``pushes`` block, in the
        scenario's order (per push ``z_before``, ``z_peak``, ``recovery_s``: from t1 until ||z||
        is back at or below ``z_before``, None if it is not before the next later push or the
        run's end, or if the push starts at t = 0), ``push_recovery_s_max`` (None if any did not
        recover) and ``push_z_peak_max`` (None if a push had no sample).
    """

    #: Samples kept before a row boundary for its typical per-sample change of z.
    _BEFORE = 51

    def __init__(self, rows, ctrl_limit: float | None = None, pushes=(), dt: float | None = None):
        rows = [(float(a), float(b)) for a, b in rows]
        pushes = [(float(a), float(b)) for a, b in pushes]
        starts = [a for a, _ in pushes]
        # each push is watched until the next one that starts later (pushes together share it)
        self._pushes = [
            _PushWatch(a, b, min((c for c in starts if c > a + 1e-12), default=np.inf)) for a, b in pushes
        ]
        self.windows = [_Window(a, b) for a, b in rows]
        self._pending = sorted({a for a, _ in rows[1:]})  # breakpoints not reached yet
        self._jumps: list[dict] = []
        self._tail_z = None  # the last _BEFORE samples of z before the current chunk
        self._n = 0
        self._has_z = False
        self._z_max = None
        self._z_final = None
        self._pos_max = -np.inf
        self._pos_final = None
        self._head_max = -np.inf
        self._phi_abs_max = -np.inf
        self._phi_gap_min = np.inf
        self._phid_max = None
        self.ctrl_limit = ctrl_limit
        self._saturated = 0
        self._rate_sq = 0.0
        self._rate_count = 0
        self._perturbed = False
        self._u_abs_max = 0.0
        self._u_slew_max = 0.0
        self._u_last = None  # (t, applied) of the previous sample, for the slew across chunks
        self._dt = dt

    def __call__(self, k0: int, chunk: RunResult) -> None:
        self.add(chunk)

    @property
    def samples(self) -> int:
        """Control samples folded in so far."""
        return self._n

    def add(self, run: RunResult) -> None:
        """Fold in the next samples of the run."""
        m = run.t.size
        if m == 0:
            return
        zn = run.z_norm
        z = run.z
        if zn is None:  # a controller without a tracking error z (an open-loop gait)
            zn = np.full(m, np.nan)
        finite = np.isfinite(zn)
        pos = position_error(run)
        head = np.abs(heading_error(run))
        phi, phid = run.phi, run.command
        if np.any(finite):
            self._has_z = True
            zf = zn[finite]
            self._z_max = float(zf.max()) if self._z_max is None else max(self._z_max, float(zf.max()))
            self._z_final = float(zf[-1])
        self._pos_max = max(self._pos_max, float(pos.max()))
        self._pos_final = float(pos[-1])
        self._head_max = max(self._head_max, float(head.max()))
        self._phi_abs_max = max(self._phi_abs_max, float(np.abs(phi).max()))
        self._phi_gap_min = min(self._phi_gap_min, float(np.abs(phi[:, 0] - phi[:, 1]).min()))
        if np.any(np.isfinite(phid)):
            mx = float(np.nanmax(np.abs(phid)))
            self._phid_max = mx if self._phid_max is None else max(self._phid_max, mx)
        for w in self.windows:
            w.add(run.t, zn, finite, pos)
        if z is not None:
            self._breakpoints(run.t, z)
        for p in self._pushes:
            p.add(run.t, zn)
        applied = run.applied  # what the actuators held: the command, unless perturbed
        if run.perturbed is not None:
            self._fold_applied(run.t, applied)
        if self.ctrl_limit is not None:
            self._saturated += int(np.count_nonzero(np.any(np.abs(applied) >= self.ctrl_limit, axis=1)))
            sq = (run.phi_dot - applied) ** 2
            ok = ~np.isnan(sq)
            self._rate_sq += float(np.sum(sq[ok]))
            self._rate_count += int(np.count_nonzero(ok))
        self._n += m

    def _fold_applied(self, t, u) -> None:
        """Extrema of the applied joint rates and of their change per second (a perturbed run)."""
        self._perturbed = True
        ok = np.all(np.isfinite(u), axis=1)
        if not np.any(ok):
            return
        t, u = t[ok], u[ok]
        self._u_abs_max = max(self._u_abs_max, float(np.abs(u).max()))
        if self._u_last is not None:
            t = np.concatenate([[self._u_last[0]], t])
            u = np.concatenate([self._u_last[1][None, :], u])
        if t.size > 1:
            # per control period: the slew limit bounds |u_k - u_{k-1}| by limit x dt, and t_k - t_{k-1}
            # read off the time axis k dt may differ from dt in the last bit
            step = np.diff(t)[:, None] if self._dt is None else self._dt
            rate = np.abs(np.diff(u, axis=0)) / step
            self._u_slew_max = max(self._u_slew_max, float(rate.max()))
        self._u_last = (float(t[-1]), u[-1].copy())

    def _breakpoints(self, t, z) -> None:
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
            lo = max(0, i - self._BEFORE)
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
        self._tail_z = zz[-self._BEFORE :].copy()

    def result(self) -> dict:
        """The metrics of the samples folded in so far (the ``metrics`` block)."""
        if self._n == 0:
            raise ValueError("no sample was folded in")
        out = {
            "z_norm_max": self._z_max if self._has_z else None,
            "z_norm_final": self._z_final if self._has_z else None,
            "position_error_max_m": self._pos_max,
            "position_error_final_m": self._pos_final,
            "heading_error_max_rad": self._head_max,
            "phi_abs_max_rad": self._phi_abs_max,
            "phi_gap_min_rad": self._phi_gap_min,
            "phi_dot_abs_max_rad_s": self._phid_max,
            "windows": [w.summary() for w in self.windows if w.seen],
            "breakpoints": list(self._jumps) if self._has_z else [],
        }
        if self._pushes:
            pushes = [p.summary() for p in self._pushes]
            out["pushes"] = pushes
            rec = [p["recovery_s"] for p in pushes]
            out["push_recovery_s_max"] = None if any(r is None for r in rec) else max(rec)
            peaks = [p["z_peak"] for p in pushes]
            out["push_z_peak_max"] = None if any(v is None for v in peaks) else max(peaks)
        if self._perturbed:  # what the actuators did, against the limits of perturbations.actuator
            out["phi_dot_applied_abs_max_rad_s"] = self._u_abs_max
            out["phi_dot_applied_slew_max_rad_s2"] = self._u_slew_max
        return out

    def command_stats(self) -> dict:
        """The command part of a physical plant's actuator metrics: the share of control instants
        with a joint-rate command at the limit, and the RMS of measured minus commanded joint
        rate, rad/s."""
        if self.ctrl_limit is None:
            raise ValueError("OnlineMetrics was made without ctrl_limit")
        return {
            "command_saturated_fraction": self._saturated / self._n,
            "rate_tracking_error_rms_rad_s": float(np.sqrt(self._rate_sq / self._rate_count))
            if self._rate_count
            else None,
        }


def summary_metrics(run: RunResult, rows) -> dict:
    """The ``metrics`` block of ``summary.json`` for a run held in memory (:class:`OnlineMetrics`
    over its samples).

    Parameters
    ----------
    run : RunResult
    rows : sequence of (t0, t1)
        Rows of the reference table, s.

    Returns
    -------
    dict
    """
    om = OnlineMetrics(rows)
    om.add(run)
    return om.result()


__all__ = [
    "OnlineMetrics",
    "breakpoint_jumps",
    "decay_rate",
    "heading_error",
    "position_error",
    "summary_metrics",
]
