"""Reference conditioning: the steps of v_r and the jumps of eta_r blended over a window.

The blended reference is held to itself: its heading and frame against a numerical flow of its
own v_r, its rates against finite differences of its values, its continuity order against the
smoothstep's, and the unblended reference unchanged bit for bit."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_reference import BREAKS, PAPER_TABLE

from snakectl.lie.se2 import X
from snakectl.reference.table import Reference

GAMMA, BETA = math.pi / 3, 0.01
H = 0.5  # half-width, s


def _blended(order=2, h=H):
    return Reference(PAPER_TABLE, GAMMA, BETA, blends=[(h, h)] * len(BREAKS), blend_order=order)


@pytest.fixture(scope="module", params=[1, 2], ids=["C1", "C2"])
def blended(request):
    return _blended(request.param)


def test_v_r_and_eta_r_are_continuous_and_their_rates_are_their_derivatives(blended):
    t = np.arange(0.0, 60.0, 1e-4)
    s = blended.sample(t)
    assert np.abs(np.diff(s.v_r, axis=0)).max() < 2e-3  # no step: at most |dv/dt| x 1e-4 s
    assert np.abs(np.diff(s.eta_r, axis=0)).max() < 5e-3
    h = 1e-6
    probe = np.concatenate([b + np.linspace(-H, H, 41)[1:-1] for b in BREAKS])
    vp, _ = blended.velocity(probe + h)
    vm, _ = blended.velocity(probe - h)
    _, slope = blended.velocity(probe)
    np.testing.assert_allclose(slope, (vp - vm) / (2 * h), atol=1e-6)
    ep, _ = blended.shape(probe + h)
    em, _ = blended.shape(probe - h)
    _, eta_dot = blended.shape(probe)
    np.testing.assert_allclose(eta_dot, (ep - em) / (2 * h), atol=1e-5)


def test_heading_and_frame_follow_the_flow_of_their_own_v_r(blended):
    """theta_r is the exact integral of the blended turn rate, g_r the flow g_dot = X(g) v_r."""

    def rhs(t, y):
        v, _ = blended.velocity(np.array(t))
        return X(y) @ v

    t_eval = np.unique(np.concatenate([np.linspace(0.0, 60.0, 241)[:-1], np.array(BREAKS) + 0.2]))
    knots = np.union1d([0.0, 60.0], blended.knots)
    y, out = np.zeros(3), []
    for a, b in itertools.pairwise(knots):
        te = t_eval[(t_eval >= a) & (t_eval < b)]
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=np.append(te, b))
        out.append(sol.y[:, :-1].T)
        y = sol.y[:, -1]
    expected = np.concatenate(out)
    got = blended.sample(t_eval).g_r
    assert np.abs(got - expected).max() < 1e-9


def test_the_blend_order_is_the_continuity_at_the_window_edges():
    """At a window's edge the second derivative of v_r jumps with C1 and not with C2."""
    edge, h = BREAKS[3] - H, 1e-5  # the straight row into the turn in place
    jumps = {}
    for order in (1, 2):
        ref = _blended(order)
        _, s = ref.velocity(edge + h * np.array([-2.0, -1.0, 1.0, 2.0]))
        second_left, second_right = (s[1] - s[0]) / h, (s[3] - s[2]) / h
        jumps[order] = np.abs(second_right - second_left).max()
    assert jumps[1] > 100 * jumps[2], jumps


def test_no_blend_is_the_unconditioned_reference_bit_for_bit():
    t = np.arange(0.0, 60.0, 1e-3)
    a = Reference(PAPER_TABLE, GAMMA, BETA).sample(t)
    b = Reference(PAPER_TABLE, GAMMA, BETA, blends=[(0.0, 0.0)] * len(BREAKS)).sample(t)
    for name in ("g_r", "v_r", "eta_r", "eta_r_dot"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_the_blend_keeps_the_rows_away_from_the_window():
    """Outside the windows v_r and eta_r are the table's; g_r deviates by what the windows turned."""
    a, b = Reference(PAPER_TABLE, GAMMA, BETA), _blended()
    t = np.arange(0.0, 60.0, 0.01)
    away = np.all(np.abs(t[:, None] - np.array(BREAKS)[None, :]) > H, axis=1)
    sa, sb = a.sample(t), b.sample(t)
    np.testing.assert_allclose(sb.v_r[away], sa.v_r[away], atol=1e-15)
    np.testing.assert_allclose(sb.eta_r[away], sa.eta_r[away], atol=1e-12)
    dev = np.linalg.norm(sb.g_r[:, :2] - sa.g_r[:, :2], axis=1).max()
    assert 1e-3 < dev < 0.3, dev


def test_overlapping_blends_are_refused():
    with pytest.raises(ValueError, match="overlaps"):
        Reference(PAPER_TABLE, GAMMA, BETA, blends=[(3.0, 3.0)] * len(BREAKS))


def test_a_blend_longer_than_a_row_is_refused():
    from test_time_scale import PAPER

    from snakectl.io.errors import ScenarioError
    from snakectl.io.loading import load_scenario

    with pytest.raises(ScenarioError, match=r"reference\.blend_s"):
        load_scenario(PAPER, {"reference.blend_s": 4.5})  # the shortest row is 4 s


@pytest.mark.full
def test_blending_the_steps_lowers_the_paper_run_s_transients(tmp_path):
    """The paper's ||z|| peaks come from the jumps of eta_r and steps of v_r; blended over 1 s,
    the peak falls (measured 2.50 -> 1.07), g_r stays within 0.3 m of the paper's path, and the
    summary says how far it moved."""
    from test_time_scale import PAPER

    from snakectl.io.loading import load_scenario
    from snakectl.io.run import run_scenario

    peaks = {}
    for blend in (0.0, 1.0):
        scen = load_scenario(PAPER, {"reference.blend_s": blend, "outputs.figures": False})
        s = run_scenario(scen, tmp_path / f"b{blend:g}", artifacts="none").summary
        assert s["completed"]
        peaks[blend] = s["metrics"]["z_norm_max"]
        cond = s["reference_conditioning"]
    assert peaks[1.0] < 0.6 * peaks[0.0], peaks
    assert 0.01 < cond["g_r_position_deviation_max_m"] < 0.3, cond
    assert cond["blend_s"] == 1.0 and cond["blend_order"] == "C2"


def test_blends_across_a_change_of_time_scale_are_the_unscaled_blends_on_each_row_s_clock():
    """Where s changes at a blended boundary, each side runs the unscaled blend on its own
    clock: g_r, eta_r the same along the path, v_r and eta_r_dot divided by the side's s, so
    the gains switched at the boundary match the reference on both sides."""
    from test_time_scale import PAPER, PER_ROW

    from snakectl.io.loading import load_scenario

    a = load_scenario(PAPER, {"reference.blend_s": 1.0})
    b = load_scenario(PAPER, {"reference.blend_s": 1.0, "time_scale": PER_ROW})
    near = np.concatenate([x + np.linspace(-0.5, 0.5, 21) for x in BREAKS])
    tau = np.unique(np.round(np.concatenate([np.linspace(0.0, 60.0, 2401), near]), 9))
    sa, sb = a.reference().sample(tau), b.reference().sample(b.clock.run_time(tau))
    s = np.asarray(PER_ROW)[sa.row][:, None]
    np.testing.assert_allclose(sb.g_r, sa.g_r, atol=1e-9)
    np.testing.assert_allclose(sb.v_r, sa.v_r / s, atol=1e-12)
    np.testing.assert_allclose(sb.eta_r, sa.eta_r, atol=1e-10)
    np.testing.assert_allclose(sb.eta_r_dot, sa.eta_r_dot / s, atol=1e-10)
