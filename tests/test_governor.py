"""The online reference governor: its clock, its rule, and a governed run against its replay."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from snakectl.io.errors import ScenarioError
from snakectl.io.loading import load_scenario
from snakectl.io.run import govern_scenario, run_scenario, simulate_scenario
from snakectl.reference.clock import PiecewiseClock
from snakectl.sim.governor import Governor, GovernorSpec

ROOT = Path(__file__).resolve().parents[1]
SLOW = ROOT / "scenarios" / "paper_section5_mujoco_slow.yaml"
ROWS = [(0.0, 5.0), (5.0, 13.0), (13.0, 60.0)]


def _random_clock(n=120, m=25, dt=0.004, seed=0):
    rng = np.random.default_rng(seed)
    clock = PiecewiseClock(ROWS, 4.0)
    for j in range(n):
        clock.append((j + 1) * m * dt, float(rng.uniform(2.0, 30.0)))
    return clock


def test_the_governors_clock_is_exact_between_its_knots():
    """tau(t) is the integral of r = 1 / s(t), r linear between knots: central differences agree
    inside every piece, tau is exact at the knots, t(tau) inverts it, s is continuous, and a clock
    rebuilt from its knots is the same clock bit for bit."""
    c = _random_clock()
    h = 1e-4
    t = np.concatenate(
        [np.linspace(a + 2 * h, b - 2 * h, 7) for a, b in zip(c.t_knots[:-1], c.t_knots[1:], strict=True)]
    )
    d = (c.paper_time(t + h) - c.paper_time(t - h)) / (2 * h)
    np.testing.assert_allclose(d, 1.0 / c.scale(t), rtol=0, atol=1e-10)  # exact for a quadratic
    np.testing.assert_array_equal(c.paper_time(c.t_knots), c.tau_knots)
    np.testing.assert_allclose(c.run_time(c.paper_time(t)), t, atol=1e-10)
    eps = 1e-9
    np.testing.assert_allclose(c.scale(c.t_knots[1:-1] - eps), c.scale(c.t_knots[1:-1] + eps), rtol=1e-6)
    again = PiecewiseClock.from_knots(ROWS, c.t_knots, c.scales)
    np.testing.assert_array_equal(again.tau_knots, c.tau_knots)
    np.testing.assert_array_equal(again.paper_time(t), c.paper_time(t))
    # past the last knot the last rate holds; the rows' run times follow
    end = c.t_knots[-1]
    assert c.paper_time(end + 1.0) - c.tau_knots[-1] == pytest.approx(1.0 / c.scales[-1])
    assert c.row_times[0] == 0.0 and np.all(np.diff(c.row_times) > 0)


def test_the_rule_doubles_halves_and_holds_within_its_bounds():
    spec = GovernorSpec(
        enabled=True,
        friction_budget=0.8,
        relax_below=0.5,
        s_min=2.0,
        s_max=16.0,
        period_s=0.1,
        double_s=0.5,
        halve_s=1.0,
        slip_budget_m_s=0.01,
    )
    g = Governor(spec, 4.0)
    for _ in range(5):  # 0.5 s over the budget: doubled
        g.next_scale(0.9)
    assert g.s == pytest.approx(8.0)
    g.next_scale(0.6)  # between relax_below x budget and the budget: held
    assert g.s == pytest.approx(8.0)
    g.next_scale(0.1, slip=0.02)  # the slip budget alone slows it too
    assert g.s > 8.0
    g.next_scale(math.inf)  # a wheel without contact: over
    for _ in range(100):
        g.next_scale(1.0)
    assert g.s == 16.0
    for _ in range(10):  # 1 s under: halved
        g.next_scale(0.1)
    assert g.s == pytest.approx(8.0)
    g.next_scale(0.1, slip=0.006)  # slip over relax_below x its budget: no relaxing
    assert g.s == pytest.approx(8.0)
    for _ in range(100):
        g.next_scale(0.0)
    assert g.s == 2.0


def _governed(tmp_path=None, **settings):
    ov = {
        "governor.enabled": True,
        "time_scale": 8.0,
        "duration": 7.0,
        "reference.blend_s": 1.0,
        "plant.slip_rate_hz": 250.0,
        "expect": [],
        **{f"governor.{k}": v for k, v in settings.items()},
    }
    return load_scenario(SLOW, ov)


def test_a_governed_run_is_its_replay_bit_for_bit():
    """The loop with the governor in it, and the run recorded on the clock it built, give the
    same measurements and commands at every control instant."""
    scen = _governed(friction_budget=0.05, s_min=4.0, s_max=12.0, double_s=0.2, halve_s=0.5)
    periods = []
    govern_scenario(scen, on_period=lambda k0, st, ct: periods.append((k0, st.copy(), ct.copy())))
    clock = scen.governed_clock
    assert len(np.unique(clock.scales)) > 5  # the governor moved the clock
    run, _, _, _ = simulate_scenario(scen)
    assert run.completed
    state = np.concatenate([p[1] for p in periods])
    ctrl = np.concatenate([p[2] for p in periods])
    n = min(len(state), run.t.size - 1)  # the recorded run's last instant holds no command
    np.testing.assert_array_equal(run.state[:n], state[:n])
    np.testing.assert_array_equal(run.ctrl[:n], ctrl[:n])
    np.testing.assert_array_equal(run.ref.ratio, clock.scale(run.t) / 8.0)


def test_the_governor_slows_over_its_budget_and_relaxes_under_it():
    """A budget no wheel can meet drives s to s_max; one every wheel meets lets it fall to s_min;
    the summary of a governed run holds what the governor did and its clock."""
    tight = _governed(friction_budget=1e-3, s_min=4.0, s_max=16.0, double_s=0.2)
    govern_scenario(tight)
    assert tight.governor_facts["s_max_reached"] == 16.0
    assert tight.governed_clock.scales[-1] == 16.0
    loose = _governed(friction_budget=1.0, relax_below=1.0, s_min=4.0, s_max=16.0, halve_s=0.5)
    govern_scenario(loose)
    assert loose.governed_clock.scales[-1] == 4.0
    assert loose.duration < tight.duration


def test_a_governed_scenario_runs_headless_with_its_governor_in_the_summary(tmp_path):
    scen = _governed(friction_budget=0.5, s_min=4.0, s_max=16.0)
    summary = run_scenario(scen, tmp_path / "run", artifacts="none").summary
    assert summary["completed"], summary["stop_message"]
    g = summary["governor"]
    assert g["settings"]["friction_budget"] == 0.5 and g["periods"] > 0 and g["stopped"] is None
    clock = summary["clock"]
    assert clock["t_s"][-1] >= summary["duration_s"] - 1e-9 and clock["paper_t_s"][-1] >= 7.0
    assert json.loads(json.dumps(summary))["duration_s"] == pytest.approx(scen.duration, abs=scen.dt)


@pytest.mark.parametrize(
    ("overrides", "says"),
    [
        ({"time_scale": [8.0] * 9}, "time_scale is the one it starts at"),
        ({"plant": {"type": "kinematic"}}, "does not measure"),
        ({"plant": {"type": "kinematic"}, "control_mode": "continuous"}, "does not measure"),
        ({"governor.period_s": 1e-4}, "shorter than a control period"),
        ({"time_scale": 2.0}, "outside [s_min, s_max]"),
        ({"governor.s_min": 40.0}, "s_min = 40 is larger than s_max = 32"),
        ({"perturbations.sensor_noise.bias.x": 0.01}, "simulated twice"),
    ],
)
def test_a_governor_it_cannot_run_is_refused(overrides, says):
    with pytest.raises(ScenarioError, match="governor") as err:
        load_scenario(SLOW, {"governor.enabled": True, "time_scale": 8.0, **overrides})
    assert says in str(err.value)
