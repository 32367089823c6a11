"""The compiled MuJoCo loop gives the numbers of the generic Python loop."""

from pathlib import Path

import numpy as np

from snakectl.controller import TFController
from snakectl.loop import run_loop
from snakectl.mujoco_loop import run_tf_mujoco
from snakectl.runner import build_plant
from snakectl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_compiled_loop_equals_the_python_loop():
    scen = load_scenario(
        ROOT / "scenarios" / "paper_section5_mujoco_slow.yaml",
        {"duration": 0.4, "control_rate_hz": 500.0, "plant.slip_rate_hz": 250.0},
    )
    from snakectl.controller import initial_alpha

    ref = scen.reference().sample(np.arange(scen.n_steps) * scen.dt)
    runs, plants = [], []
    for fast in (False, True):
        plant = build_plant(scen)
        meas = np.empty(7)
        plant.observe(meas)
        alpha0, _ = initial_alpha(meas[:3], meas[3:5], ref.g_r[0], ref.eta_r[0], scen.controller_config())
        ctl = TFController(scen.controller_config(), alpha0)
        loop = run_tf_mujoco if fast else run_loop
        runs.append(loop(plant, ctl, ref, scen.dt))
        plants.append(plant)
    a, b = runs
    assert a.completed and b.completed
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    np.testing.assert_array_equal(plants[0].slip_log(), plants[1].slip_log())
    np.testing.assert_array_equal(plants[0].liftoff_fraction(), plants[1].liftoff_fraction())
