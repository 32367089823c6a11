"""Unit tests for snakectl.reference.table: the reference table, the frame g_r and eta_r of (36)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from snakectl.lie.se2 import X
from snakectl.reference.table import Reference, Segment

GAMMA = math.pi / 3
BETA = 0.01

#: The reference table of Section V of the paper.
PAPER_TABLE = (
    Segment(0.0, 5.0, (0.0, 0.0, 0.0)),
    Segment(5.0, 13.0, (0.6, 0.0, 0.0), (0.0, 0.0, 0.05)),
    Segment(13.0, 21.0, (0.6, 0.0, 0.4), (0.0, 0.0, -0.05)),
    Segment(21.0, 28.0, (0.8, 0.0, 0.0)),
    Segment(28.0, 37.0, (0.0, 0.0, 0.4)),
    Segment(37.0, 45.0, (0.0, -0.5, 0.0)),
    Segment(45.0, 51.0, (-1.5, 0.0, 0.6)),
    Segment(51.0, 55.0, (-1.5, 0.0, -0.6)),
    Segment(55.0, 60.0, (0.0, 0.0, 0.0)),
)
BREAKS = (5.0, 13.0, 21.0, 28.0, 37.0, 45.0, 51.0, 55.0)


@pytest.fixture(scope="module")
def ref():
    return Reference(PAPER_TABLE, gamma=GAMMA, beta=BETA)


def _v_table(t):
    """v_r(t) straight from the table (rows right-open)."""
    for s in PAPER_TABLE:
        if s.t0 <= t < s.t1:
            return np.array(s.v) + np.array(s.dv_dt) * (t - s.t0)
    s = PAPER_TABLE[-1]
    return np.array(s.v) + np.array(s.dv_dt) * (t - s.t0)


def _integrate_frame(t_eval, g0=(0.0, 0.0, 0.0)):
    """g_r at t_eval by DOP853, row by row, restarting at every breakpoint."""
    t_eval = np.asarray(t_eval)
    out = np.full((t_eval.size, 3), np.nan)
    g = np.asarray(g0, dtype=float)
    for s in PAPER_TABLE:
        v0, dv = np.array(s.v), np.array(s.dv_dt)

        def rhs(t, y, v0=v0, dv=dv, t0=s.t0):
            return X(y) @ (v0 + dv * (t - t0))

        last = s is PAPER_TABLE[-1]
        mask = (t_eval >= s.t0) & ((t_eval <= s.t1) if last else (t_eval < s.t1))
        te = np.append(t_eval[mask], s.t1)
        sol = solve_ivp(rhs, (s.t0, s.t1), g, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=te)
        assert sol.success
        out[mask] = sol.y[:, :-1].T
        g = sol.y[:, -1]
    assert not np.isnan(out).any()
    return out


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_frame_matches_solve_ivp(rng, ref, dt):
    t = np.arange(0.0, 60.0, dt)
    smp = ref.sample(t)
    assert smp.g_r.shape == (t.size, 3)
    idx = np.unique(np.concatenate([[0, t.size - 1], rng.choice(t.size, size=300, replace=False)]))
    # also the grid points nearest every breakpoint, on both sides
    for b in BREAKS:
        k = int(np.searchsorted(t, b))
        idx = np.union1d(idx, [k - 1, k, k + 1])
    expected = _integrate_frame(t[idx])
    err = np.abs(smp.g_r[idx] - expected).max()
    assert err < 1e-9, f"max |g_r - solve_ivp| = {err:.3e} on a {dt} s grid"
    # the angle is exact
    np.testing.assert_allclose(smp.g_r[:, 2], ref.theta(t), rtol=0, atol=0)


def test_frame_moves(ref):
    # the check above is not vacuous: the frame travels metres and turns
    smp = ref.sample(np.arange(0.0, 60.0, 0.01))
    assert np.ptp(smp.g_r[:, 0]) > 1.0 and np.ptp(smp.g_r[:, 1]) > 1.0
    assert np.ptp(smp.g_r[:, 2]) > 1.0


def test_frame_with_offset_start():
    g0 = (1.0, -2.0, 0.7)
    ref = Reference(PAPER_TABLE, gamma=GAMMA, beta=BETA, g0=g0)
    t = np.arange(0.0, 60.0, 0.01)
    idx = np.arange(0, t.size, 97)
    err = np.abs(ref.sample(t).g_r[idx] - _integrate_frame(t[idx], g0)).max()
    assert err < 1e-9, f"max |g_r - solve_ivp| = {err:.3e}"


def test_velocity_matches_table(ref):
    t = np.linspace(0.0, 60.0, 1237)
    v, _ = ref.velocity(t)
    expected = np.array([_v_table(s) for s in t])
    np.testing.assert_allclose(v, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ref.sample(t).v_r, expected, rtol=0, atol=1e-14)


def test_velocity_right_continuous_at_breakpoints(ref):
    for b in BREAKS:
        v_at, _ = ref.velocity(np.array(b))
        v_after, _ = ref.velocity(np.array(b + 1e-9))
        np.testing.assert_allclose(v_at, v_after, rtol=0, atol=1e-9)
        row = next(s for s in PAPER_TABLE if s.t0 == b)
        np.testing.assert_array_equal(v_at, row.v)
    # in sample(), too
    smp = ref.sample(np.array([0.0, *BREAKS]))
    for k, b in enumerate(BREAKS, start=1):
        row = next(s for s in PAPER_TABLE if s.t0 == b)
        np.testing.assert_array_equal(smp.v_r[k], row.v)
        assert smp.row[k] == PAPER_TABLE.index(row)


def test_turn_rate_continuous_at_13_and_21(ref):
    for b, value in [(13.0, 0.4), (21.0, 0.0)]:
        before, _ = ref.velocity(np.array(b - 1e-9))
        at, _ = ref.velocity(np.array(b))
        assert abs(before[2] - value) < 1e-9
        assert abs(at[2] - value) < 1e-15


def _eta_36(v):
    v = np.atleast_2d(v)
    rho = v[:, 2] * v[:, 0] / (v[:, 0] ** 2 + BETA)
    tg, cg = math.tan(GAMMA), math.cos(GAMMA)
    return np.stack([tg + rho / cg, -tg + rho / cg], axis=1)


def test_eta_r_follows_eq36(ref):
    t = np.arange(0.0, 60.0, 0.01)
    smp = ref.sample(t)
    np.testing.assert_allclose(smp.eta_r, _eta_36(smp.v_r), rtol=0, atol=1e-13)
    np.testing.assert_allclose(smp.eta_r[:, 0] - smp.eta_r[:, 1], 2 * math.tan(GAMMA), rtol=0, atol=1e-13)
    np.testing.assert_allclose(smp.phi_r, 2 * np.arctan(smp.eta_r), rtol=0, atol=0)
    # the reference shape is not constant (the check would otherwise be weak)
    assert np.ptp(smp.eta_r[:, 0]) > 1.0


def test_eta_r_regularised_where_v1_vanishes(ref):
    # on the turn-in-place row v_r1 = 0: rho = 0 (no division by zero) and eta_r is the stance
    eta, eta_dot = ref.shape(np.array([30.0, 33.0]))
    tg = math.tan(GAMMA)
    np.testing.assert_allclose(eta, [[tg, -tg], [tg, -tg]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(eta_dot, 0.0, atol=0)


def test_eta_r_dot_matches_finite_difference(rng, ref):
    h = 1e-5
    checked = 0
    for s in PAPER_TABLE:
        t = rng.uniform(s.t0 + 10 * h, s.t1 - 10 * h, size=20)
        _, eta_dot = ref.shape(t)
        fd = (ref.shape(t + h)[0] - ref.shape(t - h)[0]) / (2 * h)
        np.testing.assert_allclose(eta_dot, fd, rtol=0, atol=1e-8)
        checked += int(np.any(np.abs(eta_dot) > 1e-3))
    assert checked >= 2  # rows 5-13 and 13-21 have a varying shape


def test_eta_r_continuity_at_breakpoints(ref):
    eps = 1e-9
    for b in BREAKS:
        before, _ = ref.shape(np.array(b - eps))
        at, _ = ref.shape(np.array(b))
        jump = np.abs(at - before).max()
        if b in (5.0, 13.0, 21.0, 28.0, 37.0):
            assert jump < 1e-7, f"eta_r jumps by {jump} at t={b}"
        else:
            assert jump > 0.1, f"eta_r should jump at t={b}, jumps by {jump}"
    # and the jumps at 45, 51, 55 are the ones (36) predicts
    for b in (45.0, 51.0, 55.0):
        before, _ = ref.shape(np.array(b - eps))
        at, _ = ref.shape(np.array(b))
        np.testing.assert_allclose(before, _eta_36(_v_table(b - eps))[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(at, _eta_36(_v_table(b))[0], rtol=0, atol=1e-12)


def test_properties(ref):
    assert ref.end_time == 60.0
    np.testing.assert_array_equal(ref.breakpoints, BREAKS)
    rows = ref.row_of(np.array([0.0, 4.999, 5.0, 59.9, 60.0, 70.0]))
    np.testing.assert_array_equal(rows, [0, 0, 1, 8, 8, 8])


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "segments",
    [
        pytest.param((), id="empty"),
        pytest.param((Segment(1.0, 5.0, (0.0, 0.0, 0.0)),), id="not-starting-at-0"),
        pytest.param((Segment(0.0, 5.0, (0.0, 0.0, 0.0)), Segment(5.5, 8.0, (0.0, 0.0, 0.0))), id="gap"),
        pytest.param((Segment(0.0, 5.0, (0.0, 0.0, 0.0)), Segment(4.0, 8.0, (0.0, 0.0, 0.0))), id="overlap"),
        pytest.param((Segment(0.0, 0.0, (0.0, 0.0, 0.0)),), id="t1-equals-t0"),
        pytest.param(
            (Segment(0.0, 5.0, (0.0, 0.0, 0.0)), Segment(5.0, 3.0, (0.0, 0.0, 0.0))), id="t1-before-t0"
        ),
    ],
)
def test_invalid_tables_rejected(segments):
    with pytest.raises(ValueError):
        Reference(segments, gamma=GAMMA, beta=BETA)


@pytest.mark.parametrize("beta", [0.0, -0.01, float("nan")])
def test_invalid_beta_rejected(beta):
    with pytest.raises(ValueError):
        Reference(PAPER_TABLE, gamma=GAMMA, beta=beta)


def test_valid_table_accepted():
    """A contiguous part of the table is accepted and gives the reference those rows describe."""
    ref = Reference(PAPER_TABLE[:3], gamma=GAMMA, beta=1e-6)
    assert ref.end_time == 21.0
    np.testing.assert_array_equal(ref.breakpoints, [5.0, 13.0])
    s = ref.sample(np.array([0.0, 4.0, 9.0, 20.0]))
    np.testing.assert_array_equal(s.row, [0, 0, 1, 2])
    np.testing.assert_allclose(s.v_r[2], [0.6, 0.0, 0.05 * 4.0], atol=1e-15)
    np.testing.assert_array_equal(s.g_r[:2], np.zeros((2, 3)))  # at rest on the first row


@pytest.mark.parametrize(
    "t",
    [
        pytest.param(np.array([0.1, 0.2, 0.3]), id="not-starting-at-0"),
        pytest.param(np.array([0.0, 0.2, 0.2, 0.3]), id="repeated"),
        pytest.param(np.array([0.0, 0.3, 0.2]), id="decreasing"),
        pytest.param(np.array([]), id="empty"),
        pytest.param(np.zeros((2, 2)), id="2d"),
    ],
)
def test_sample_rejects_bad_times(ref, t):
    with pytest.raises(ValueError):
        ref.sample(t)


def test_sample_single_time(ref):
    smp = ref.sample(np.array([0.0]))
    np.testing.assert_array_equal(smp.g_r, [[0.0, 0.0, 0.0]])
