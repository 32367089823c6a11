"""Time scaling: a slowed-down scenario traces the same path on the kinematic plant."""

from pathlib import Path

import numpy as np
import pytest

from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_section5.yaml"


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
    assert rb.scale_changes() == [(28.0, 4.0), (64.0, 2.0), (80.0, 1.0)]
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
    for t_change, _ in rb.scale_changes():
        t = np.array([0.0, t_change - 1e-9, t_change])
        g = rb.sample(t).g_r
        assert np.abs(g[2] - g[1]).max() < 1e-8


def _x_against_unscaled(schedule_gains: bool) -> float:
    """Largest |x(tau) - x_unscaled(tau)| of the paper's continuous loop under PER_ROW, m."""
    import snakectl.control.tf.controller as tf_controller

    runs = []
    for ts, rate in ((1.0, 2000.0), (PER_ROW, 8000.0)):
        scen = load_scenario(PAPER, {"time_scale": ts, "control_rate_hz": rate, "duration": 45.0})
        keep = tf_controller.TFController.rescale_time
        if not schedule_gains and ts is PER_ROW:
            tf_controller.TFController.rescale_time = lambda self, ratio: None
        try:
            run = simulate_scenario(scen)[0]
        finally:
            tf_controller.TFController.rescale_time = keep
        assert run.completed
        runs.append((scen, run))
    (_, a), (sb, b) = runs
    x = np.interp(a.t, sb.clock.paper_time(b.t), b.g[:, 0])
    return float(np.abs(x - a.g[:, 0]).max())


def test_per_row_closed_loop_is_the_unscaled_one_on_the_stretched_clock():
    """With the gains rescaled where s changes (k / s on each row), the continuous closed loop on
    the stretched clock is the unscaled one: they agree to the RK4 error. Left at the first
    row's gains, the stretched rows converge at the wrong rate and the paths part."""
    rescaled, fixed = _x_against_unscaled(True), _x_against_unscaled(False)
    assert rescaled < 1e-6, rescaled
    assert fixed > 100 * rescaled, (rescaled, fixed)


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
