"""Time scaling: a slowed-down scenario traces the same path on the kinematic plant."""

from pathlib import Path

import numpy as np
import pytest

from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

PAPER = Path(__file__).resolve().parents[1] / "snakectl" / "scenarios" / "paper_section5.yaml"


def test_scaled_scenario_has_scaled_reference_and_gains():
    a = load_scenario(PAPER, {"time_scale": 1.0})
    b = load_scenario(PAPER, {"time_scale": 4.0})
    assert b.duration == 4 * a.duration
    assert b.controller_spec().k_g == a.controller_spec().k_g / 4
    assert b.controller_spec().k_eta == a.controller_spec().k_eta / 4
    ra, rb = a.reference(), b.reference()
    assert rb.beta == ra.beta / 16
    t = np.linspace(0.0, a.duration, 601)
    sa, sb = ra.sample(t), rb.sample(4 * t)
    np.testing.assert_allclose(sb.g_r, sa.g_r, atol=1e-12)
    np.testing.assert_allclose(sb.v_r, sa.v_r / 4, atol=1e-15)
    np.testing.assert_allclose(sb.eta_r, sa.eta_r, atol=1e-12)
    np.testing.assert_allclose(sb.eta_r_dot, sa.eta_r_dot / 4, atol=1e-12)


@pytest.mark.parametrize("mode", ["continuous", "zoh"])
def test_closed_loop_traces_the_same_path_at_s_1_and_s_4(mode):
    """Same number of control steps per unit of path (rate / s), so the discrete loops match."""
    runs = []
    for s in (1.0, 4.0):
        scen = load_scenario(
            PAPER, {"time_scale": s, "control_rate_hz": 1000.0 / s, "control_mode": mode, "duration": 30.0}
        )
        run, _, _, _ = simulate_scenario(scen)
        assert run.completed
        runs.append(run)
    a, b = runs
    assert a.t.size == b.t.size
    np.testing.assert_allclose(b.t, 4 * a.t, rtol=1e-12)
    dxy = np.linalg.norm(a.g[:, :2] - b.g[:, :2], axis=1).max()
    assert dxy < 1e-8, dxy
    np.testing.assert_allclose(b.phi, a.phi, atol=1e-8)
    np.testing.assert_allclose(b.z, a.z, atol=1e-8)


#: A per-row slow-down of the paper's table: the turn in place and the lateral row stretched.
PER_ROW = [1.0, 1.0, 1.0, 1.0, 4.0, 2.0, 1.0, 1.0, 1.0]


def test_per_row_reference_traces_the_same_path_row_by_row():
    """Each row stretched by its own s: the same g_r along the path (continuous where s changes),
    v_r / s, eta_r unchanged (beta / s^2 per row), eta_r_dot / s, each on the row's own clock."""
    a = load_scenario(PAPER, {"time_scale": 1.0})
    b = load_scenario(PAPER, {"time_scale": PER_ROW})
    clock = b.clock
    assert b.duration == pytest.approx(60.0 + 3 * 9.0 + 8.0, abs=1e-12)
    assert [r for r, _ in b.rows][4:7] == pytest.approx([28.0, 64.0, 80.0])
    ra, rb = a.reference(), b.reference()
    changes = clock.row_times[4:7]
    np.testing.assert_array_equal(changes, [28.0, 64.0, 80.0])
    tau = np.linspace(0.0, 60.0, 1201)
    sa, sb = ra.sample(tau), rb.sample(clock.run_time(tau))
    s = np.asarray(PER_ROW)[sa.row]
    np.testing.assert_array_equal(sb.row, sa.row)
    np.testing.assert_allclose(sb.g_r, sa.g_r, atol=1e-11)
    np.testing.assert_allclose(sb.v_r, sa.v_r / s[:, None], atol=1e-15)
    np.testing.assert_allclose(sb.eta_r, sa.eta_r, atol=1e-12)
    np.testing.assert_allclose(sb.eta_r_dot, sa.eta_r_dot / s[:, None], atol=1e-12)
    np.testing.assert_allclose(clock.paper_time(clock.run_time(tau)), tau, atol=1e-12)
    # g_r is continuous across a change of s: the left and right limits agree
    for t_change in changes:
        t = np.array([0.0, t_change - 1e-9, t_change])
        g = rb.sample(t).g_r
        assert np.abs(g[2] - g[1]).max() < 1e-8


def _x_against_unscaled(schedule_gains: bool, ramp: float = 0.0) -> float:
    """Largest |x(tau) - x_unscaled(tau)| of the paper's continuous loop under PER_ROW (s stepping
    at the row boundaries, or along ramps of ``ramp`` paper s), m."""
    import snakectl.control.tf.controller as tf_controller

    runs = []
    for ts, rate in ((1.0, 2000.0), (PER_ROW, 8000.0)):
        scen = load_scenario(
            PAPER, {"time_scale": ts, "control_rate_hz": rate, "duration": 45.0, "time_scale_ramp_s": ramp}
        )
        keep = tf_controller.TFController._rates
        if not schedule_gains and ts is PER_ROW:  # the law's gains left out of the loops' rate entries
            tf_controller.TFController._rates = lambda self: (np.empty(0, dtype=np.int64), np.empty(0))
        try:
            run = simulate_scenario(scen)[0]
        finally:
            tf_controller.TFController._rates = keep
        assert run.completed
        runs.append((scen, run))
    (_, a), (sb, b) = runs
    tau = sb.clock.paper_time(b.t)
    inside = a.t <= tau[-1]  # a ramped run's last instant may fall short of the paper's end
    x = np.interp(a.t[inside], tau, b.g[:, 0])
    return float(np.abs(x - a.g[inside, 0]).max())


@pytest.mark.full
def test_per_row_closed_loop_is_the_unscaled_one_on_the_stretched_clock():
    """With the gains rescaled where s changes (k / s on each row), the continuous closed loop on
    the stretched clock is the unscaled one: they agree to the RK4 error. Left at the first
    row's gains, the stretched rows converge at the wrong rate and the paths part."""
    rescaled, fixed = _x_against_unscaled(True), _x_against_unscaled(False)
    assert rescaled < 1e-6, rescaled
    assert fixed > 100 * rescaled, (rescaled, fixed)


def test_a_ramped_clock_is_smooth_and_exact():
    """Ramps of the slow-down: dtau/dt = 1 / s(t) (the closed form of tau against central
    differences), s continuous with a continuous slope, each ramp in the faster row beside the
    boundary, the boundary itself at the slower s; t(tau) inverts tau(t); the reference read on
    this clock has v_r = v_r,paper(tau) / s(t)."""
    a = load_scenario(PAPER)
    b = load_scenario(PAPER, {"time_scale": PER_ROW, "time_scale_ramp_s": 1.0})
    c = b.clock
    # 28 (1 -> 4): the ramp ends the faster row 3; 37 (4 -> 2) and 45 (2 -> 1): they start rows 5, 6
    np.testing.assert_allclose(c.paper_time(c.ramps), [[27.0, 28.0], [37.0, 38.0], [45.0, 46.0]], atol=1e-12)
    assert (
        c.scale(c.row_times[4]) == 4.0 and c.scale(c.row_times[5]) == 4.0 and c.scale(c.row_times[6]) == 2.0
    )
    assert b.duration == pytest.approx(c.run_time(60.0))
    t = np.linspace(0.0, b.duration, 200_001)
    h = t[1] - t[0]
    tau, s = c.paper_time(t), c.scale(t)
    # the central difference's own error, h^2 max|r''| / 6, is 6e-8 on these ramps
    np.testing.assert_allclose((tau[2:] - tau[:-2]) / (2 * h), 1.0 / s[1:-1], atol=1e-7)
    # r = 1 / s moves by at most 0.75: a step would show as such, a kink as a jump of its slope
    # (~ 0.9 h = 4e-4 in the second difference), the smooth ramp as r'' h^2 < 4e-7
    r = 1.0 / s
    assert np.abs(np.diff(r)).max() < 1e-3 and np.abs(np.diff(r, 2)).max() < 1e-6
    np.testing.assert_allclose(c.run_time(tau), t, atol=1e-9)
    sb = b.reference().sample(t[::50])
    sa = a.reference().sample(tau[::50])
    np.testing.assert_allclose(sb.g_r, sa.g_r, atol=1e-11)
    np.testing.assert_allclose(sb.v_r, sa.v_r / s[::50, None], atol=1e-15)
    np.testing.assert_array_equal(sb.ratio, s[::50])


def test_per_row_closed_loop_on_a_ramped_clock_is_the_unscaled_one():
    """With s passing along 1 s ramps and the gains following it at every RK4 stage, the
    continuous closed loop is still the unscaled one read at tau(t) (a driftless loop with a law
    homogeneous in its rates): they agree to the RK4 error."""
    err = _x_against_unscaled(True, ramp=1.0)
    assert err < 1e-6, err


def test_a_ramp_that_does_not_fit_its_row_is_refused():
    from snakectl.io.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"key .time_scale_ramp_s.*row 3 \(21 - 28 s\) is 7 s long"):
        load_scenario(PAPER, {"time_scale": PER_ROW, "time_scale_ramp_s": 5.0, "reference.blend_s": 4.0})


def test_per_row_time_scale_of_the_wrong_length_is_refused(tmp_path):
    from snakectl.io.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"time_scale lists 2 factors, but reference\.table has 9 rows"):
        load_scenario(PAPER, {"time_scale": [1.0, 2.0]})


def test_per_row_time_scale_needs_a_controller_that_can_rescale_its_time():
    """The open-loop undulation slows down as a whole, but has no gains to change mid-run."""
    from snakectl.io.errors import ScenarioError

    undulation = PAPER.parent / "undulation_open_loop.yaml"
    table = {
        "reference.table": [{"t0": 0.0, "t1": 30.0, "v": [0, 0, 0]}, {"t0": 30.0, "t1": 60.0, "v": [0, 0, 0]}]
    }
    assert load_scenario(undulation, {**table, "time_scale": [2.0, 2.0]}).duration == 120.0
    with pytest.raises(ScenarioError, match="rescale_time"):
        load_scenario(undulation, {**table, "time_scale": [1.0, 2.0]})


@pytest.mark.parametrize(
    ("value", "key", "says"),
    [
        ([1.0, -2.0], "time_scale[1]", "greater than or equal to 1 (got -2"),
        ([1.0, 2000.0], "time_scale[1]", "less than or equal to 1000 (got 2000"),
        (0.0, "time_scale", "greater than or equal to 1 (got 0"),
    ],
)
def test_a_bad_time_scale_entry_is_named_with_its_bound(value, key, says):
    """A bad factor of a list is reported at its index with the bound, not as the other member of
    the number-or-list union."""
    from snakectl.io.errors import ScenarioError

    with pytest.raises(ScenarioError) as info:
        load_scenario(PAPER, {"time_scale": value})
    assert f"key '{key}'" in info.value.message and says in info.value.message, info.value.message
