"""The MuJoCo plant's compiled loop gives the numbers of the generic Python loop."""

from pathlib import Path

import numpy as np
import pytest

from snakectl.io.loading import load_scenario
from snakectl.io.run import build_plant
from snakectl.sim import simulate

ROOT = Path(__file__).resolve().parents[1]


def test_compiled_loop_equals_the_python_loop():
    scen = load_scenario(
        ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_slow.yaml",
        {"duration": 0.4, "control_rate_hz": 500.0, "plant.slip_rate_hz": 250.0},
    )
    runs, plants = [], []
    for compiled in (False, True):
        plant = build_plant(scen)
        ctl = scen.build_controller()
        run, _ = simulate(plant, ctl, scen.reference(), scen.dt, scen.n_steps, compiled=compiled)
        runs.append(run)
        plants.append(plant)
    a, b = runs
    assert a.completed and b.completed
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    np.testing.assert_array_equal(plants[0].slip_log(), plants[1].slip_log())
    np.testing.assert_array_equal(plants[0].liftoff_fraction(), plants[1].liftoff_fraction())


@pytest.mark.parametrize("ramp", [0.0, 0.05])
def test_compiled_loop_equals_the_python_loop_across_a_change_of_time_scale(ramp):
    """A per-row time scale changes the gains mid-run, in one step or along a ramp of the clock:
    both loops set them from the same per-instant ratio."""
    table = [
        {"t0": 0.0, "t1": 0.2, "v": [0.05, 0.0, 0.0]},
        {"t0": 0.2, "t1": 0.5, "v": [0.05, 0.0, 0.05]},
    ]
    scen = load_scenario(
        ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_slow.yaml",
        {
            "duration": 0.4,
            "time_scale": [1.0, 2.0],
            "time_scale_ramp_s": ramp,
            "reference.table": table,
            "control_rate_hz": 500.0,
            "plant.slip_rate_hz": 250.0,
            "expect": [],
        },
    )
    ratio = scen.reference().sample(np.arange(scen.n_steps) * scen.dt).ratio
    assert ratio[0] == 1.0 and ratio[-1] == 2.0
    assert (np.unique(ratio).size > 20) == (ramp > 0)  # a ramp passes through every instant's s
    runs = []
    for compiled in (False, True):
        plant = build_plant(scen)
        ctl = scen.build_controller()
        run, _ = simulate(plant, ctl, scen.reference(), scen.dt, scen.n_steps, compiled=compiled)
        runs.append((run, ctl))
    (a, ca), (b, cb) = runs
    assert a.completed and b.completed and abs(a.t[-1] - scen.duration) <= 0.5 * scen.dt
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    assert ca.params[1] == cb.params[1] == scen.spec.controller.k_g / 2.0
