"""Summary metrics of a run, computed once here and recorded everywhere from here.

All metrics use every control sample. Errors are measured in the world frame: the position
error is the distance from P_c to the reference origin, m; the heading error is
``theta - theta_r`` folded into (-pi, pi], rad.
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


def summary_metrics(run: RunResult, rows) -> dict:
    """The ``metrics`` block of ``summary.json``.

    Parameters
    ----------
    run : RunResult
    rows : sequence of (t0, t1)
        Rows of the reference table, s.

    Returns
    -------
    dict
    """
    zn = run.z_norm
    if zn is None:  # a controller without a tracking error z (an open-loop gait)
        zn = np.full(run.t.size, np.nan)
    finite = np.isfinite(zn)
    has_z = bool(np.any(finite))
    pos = position_error(run)
    head = np.abs(heading_error(run))
    phi = run.phi
    phid = run.command
    windows = []
    for t0, t1 in rows:
        sel = (run.t >= t0) & (run.t < t1)
        selz = sel & finite
        if not np.any(sel):
            continue
        windows.append(
            {
                "t0": float(t0),
                "t1": float(t1),
                "z_norm_max": float(zn[selz].max()) if np.any(selz) else None,
                "z_norm_final": float(zn[selz][-1]) if np.any(selz) else None,
                "position_error_max_m": float(pos[sel].max()),
                "z_decay_rate": decay_rate(run.t[selz], zn[selz]) if np.any(selz) else None,
            }
        )
    return {
        "z_norm_max": float(np.max(zn[finite])) if has_z else None,
        "z_norm_final": float(zn[finite][-1]) if has_z else None,
        "position_error_max_m": float(pos.max()),
        "position_error_final_m": float(pos[-1]),
        "heading_error_max_rad": float(head.max()),
        "phi_abs_max_rad": float(np.abs(phi).max()),
        "phi_gap_min_rad": float(np.abs(phi[:, 0] - phi[:, 1]).min()),
        "phi_dot_abs_max_rad_s": float(np.nanmax(np.abs(phid))) if np.any(np.isfinite(phid)) else None,
        "windows": windows,
        "breakpoints": breakpoint_jumps(run, [r[0] for r in rows[1:]]) if has_z else [],
    }


__all__ = ["breakpoint_jumps", "decay_rate", "heading_error", "position_error", "summary_metrics"]
