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
SLOW = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_slow.yaml"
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


def _governed(tmp_path=None, extra=None, **settings):
    ov = {
        **(extra or {}),
        "governor.enabled": True,
        "time_scale": 8.0,
        "duration": 7.0,
        "reference.blend_s": 1.0,
        "plant.slip_rate_hz": 250.0,
        "expect": [],
        **{f"governor.{k}": v for k, v in settings.items()},
    }
    return load_scenario(SLOW, ov)


@pytest.mark.parametrize(
    "extra",
    [
        {},
        # the channel's draws belong to instants, not to the passes: both see the same noise
        {"perturbations.sensor_noise.std.x": 0.005, "perturbations.delay.actuation_s": 0.008},
    ],
)
def test_a_governed_run_is_its_replay_bit_for_bit(extra):
    """The loop with the governor in it, and the run recorded on the clock it built, give the
    same measurements and commands at every control instant, perturbed or not."""
    scen = _governed(extra=extra, friction_budget=0.05, s_min=4.0, s_max=12.0, double_s=0.2, halve_s=0.5)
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
        ({"governor.s_min": 40.0}, "governor.s_min = 40 is larger than governor.s_max = 32"),
        ({"perturbations.pushes": [{"t_s": 10.0, "force_n": 5.0}]}, "timed on the run's clock"),
        ({"time_scale_ramp_s": 1.0}, "time_scale_ramp_s: 0"),
        ({"plant.slip_rate_hz": 5.0}, "less than once per governor period"),
    ],
)
def test_a_governor_it_cannot_run_is_refused(overrides, says):
    with pytest.raises(ScenarioError, match="governor") as err:
        load_scenario(SLOW, {"governor.enabled": True, "time_scale": 8.0, **overrides})
    assert says in str(err.value)


def test_a_governor_needs_a_controller_that_can_change_its_time_scale():
    """The open-loop undulation has no gains to follow the clock with: refused at loading, not
    at the run's first step."""
    undulation = ROOT / "snakectl" / "scenarios" / "undulation_open_loop.yaml"
    ov = {"governor.enabled": True, "time_scale": 8.0, "plant": {"type": "mujoco"}, "control_mode": "zoh"}
    with pytest.raises(ScenarioError, match=r"key 'governor'.*rescale_time"):
        load_scenario(undulation, ov)


def test_a_clock_with_blends_and_two_ramps_in_a_row():
    """Rows at s = 4, 1, 3, 2 with 1 s blends and 1 s ramps: the fast row 1 holds a ramp at each
    end, each beside its blend window; every boundary (and its whole blend window) runs at the
    slower neighbour's s; dtau/dt = 1 / s throughout; past a final ramp its end rate holds."""
    from snakectl.reference.clock import RunClock

    rows = [(0.0, 5.0), (5.0, 10.0), (10.0, 15.0), (15.0, 20.0)]
    c = RunClock(rows, [4.0, 1.0, 3.0, 2.0], ramp_s=1.0, blend_s=1.0)
    # 4 -> 1 ramps in row 1 after its blend half; 1 -> 3 in row 1 before the next; 3 -> 2 in row 3
    np.testing.assert_allclose(c.paper_time(c.ramps), [[5.5, 6.5], [8.5, 9.5], [15.5, 16.5]], atol=1e-12)
    for b, slower in ((5.0, 4.0), (10.0, 3.0), (15.0, 3.0)):
        t = c.run_time(np.linspace(b - 0.5, b + 0.5, 11))
        np.testing.assert_allclose(c.scale(t), slower, rtol=1e-12)
    t = np.linspace(0.0, c.row_times[-1], 400_001)
    h = t[1] - t[0]
    tau = c.paper_time(t)
    np.testing.assert_allclose((tau[2:] - tau[:-2]) / (2 * h), 1.0 / c.scale(t[1:-1]), atol=1e-7)
    end = RunClock([(0.0, 5.0), (5.0, 6.0)], [4.0, 1.0], ramp_s=1.0)  # the last piece is a ramp
    t_end = end.row_times[-1]
    assert end.paper_time(t_end + 1.0) == pytest.approx(7.0, abs=1e-12)
    assert end.scale(t_end + 1.0) == 1.0
