"""The MuJoCo plant: readings against the kinematic conventions, and the slip measurements."""

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from snakectl.analysis.slip import WHEEL_ORDER, slip_series, slip_summary
from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario
from snakectl.kinematics.snake import nominal_stance, segment_poses
from snakectl.plants import STATE_SIZE, MujocoPlant, MujocoPlantSpec
from snakectl.plants.mujoco.model import rc_pose

ROOT = Path(__file__).resolve().parents[1]
GAMMA = math.pi / 3


@pytest.fixture(scope="module")
def plant():
    return MujocoPlant(MujocoPlantSpec(settle_s=0.5))


def test_reading_is_the_kinematic_g_and_phi(rng, plant):
    for _ in range(4):
        g0 = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3)])
        phi0 = nominal_stance(GAMMA) + rng.uniform(-0.4, 0.4, 2)
        plant.reset(g0, phi0)
        out = np.empty(STATE_SIZE)
        plant.observe(out)
        # settling at rest moves the snake by micrometres only
        np.testing.assert_allclose(out[:2], g0[:2], atol=1e-4)
        assert abs((out[2] - g0[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-4
        np.testing.assert_allclose(out[3:5], phi0, atol=1e-4)
        # the reading agrees with the r_c site and with the kinematic segment poses
        mujoco.mj_forward(plant.model, plant.data)
        site = rc_pose(plant.data, plant.index)
        np.testing.assert_allclose(site[:2], out[:2], atol=1e-9)
        assert abs((site[2] - out[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-9
        sp = segment_poses(out[:3], out[3:5], GAMMA)
        axles = plant.data.site_xpos[plant.index.axle_site][:, :2]
        np.testing.assert_allclose(axles, sp.axles, atol=1e-6)


def test_heading_is_unwrapped_across_pi(plant):
    plant.reset(np.array([0.0, 0.0, np.pi - 0.01 + GAMMA * 0]), nominal_stance(GAMMA))
    out = np.empty(STATE_SIZE)
    plant.observe(out)
    # spin the snake in place by hand: theta must go past pi continuously
    d = plant.data
    for _ in range(50):
        d.qvel[plant.index.root_dof + 5] = 1.0
        mujoco.mj_step(plant.model, d)
        plant.observe(out)
    assert out[2] > np.pi


def _log_after_forward(plant, qvel_edit):
    plant.reset(np.zeros(3), nominal_stance(GAMMA))
    qvel_edit(plant)
    mujoco.mj_forward(plant.model, plant.data)
    return plant.snapshot_row()[None, :]


def test_slip_is_zero_when_rolling_and_equals_an_imposed_side_velocity(plant):
    r = plant.spec.wheel_radius
    ix = plant.index

    def roll_straight(p):
        # the whole snake is straight and moves forward at 0.2 m/s with its wheels rolling
        p.data.qpos[ix.phi_qpos] = 0.0
        mujoco.mj_forward(p.model, p.data)
        p.data.qvel[:] = 0.0
        p.data.qvel[ix.root_dof : ix.root_dof + 3] = p.data.xmat[ix.mid_body].reshape(3, 3)[:, 0] * 0.2
        p.data.qvel[ix.wheel_dof] = 0.2 / r

    log = _log_after_forward(plant, roll_straight)
    s = slip_series(log, plant.layout, r, plant.spec.friction)
    np.testing.assert_allclose(s["lateral"], 0.0, atol=1e-9)
    np.testing.assert_allclose(s["rolling"], 0.0, atol=1e-9)
    assert s["speed"][0] == pytest.approx(0.2, rel=1e-9)

    def slide_sideways(p):
        p.data.qvel[:] = 0.0
        y = p.data.xmat[ix.mid_body].reshape(3, 3)[:, 1]
        p.data.qvel[ix.root_dof : ix.root_dof + 3] = 0.1 * y

    log = _log_after_forward(plant, slide_sideways)
    s = slip_series(log, plant.layout, r, plant.spec.friction)
    # every wheel slides at 0.1 m/s across the mid axle; outer axles at their own angle
    assert abs(s["axle_lateral"][0, 1]) == pytest.approx(0.1, rel=1e-9)
    mid = [WHEEL_ORDER.index("mid_left"), WHEEL_ORDER.index("mid_right")]
    np.testing.assert_allclose(np.abs(s["lateral"][0, mid]), 0.1, rtol=1e-9)
    np.testing.assert_allclose(s["rolling"][0, mid], 0.0, atol=1e-9)


def test_wheel_loads_at_rest_add_up_to_the_weight(plant):
    plant.reset(np.zeros(3), nominal_stance(GAMMA))
    for _ in range(200):
        plant.step(np.zeros(2), 0.001)
    s = slip_series(plant.slip_log()[-50:], plant.layout, plant.spec.wheel_radius, plant.spec.friction)
    weight = float(np.sum(plant.model.body_mass)) * 9.81
    assert np.sum(s["normal"][-1]) == pytest.approx(weight, rel=1e-3)
    assert np.all(s["found"][-1])


def test_slow_open_loop_undulation_rolls_without_slip():
    """0.4 rad at 0.1 Hz around the nominal stance, mu = 1, 60 s."""
    scen = load_scenario(ROOT / "snakectl" / "scenarios" / "undulation_open_loop.yaml")
    assert scen.spec.plant.friction == 1.0 and scen.spec.duration == 60.0
    run, _, pl, _ = simulate_scenario(scen)
    assert run.completed, run.stop_message
    weight = float(np.sum(pl.model.body_mass)) * 9.81
    s = slip_summary(pl.slip_log(), pl.layout, pl.spec.wheel_radius, weight / 6, GAMMA, pl.spec.friction)
    assert s["speed_rms_m_s"] > 0.05  # it does move
    assert s["worst_wheel_lateral_rms_pct"] < 0.2, s["worst_wheel_lateral_rms_pct"]
    assert s["replay_drift"]["path_length_m"] > 3.0
    assert s["replay_drift"]["position_max_pct_of_path"] < 0.5, s["replay_drift"]
    assert s["liftoff_fraction_max"] == 0.0


def test_paper_scenario_at_its_own_speed_stops_with_a_physical_diagnosis(tmp_path):
    """At s = 1 the joint rates reach tens of rad/s: the run must stop (not crash) and say why,
    with the slip, lift-off and friction-use figures in its summary."""
    import json
    import subprocess
    import sys

    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakectl.cli",
            "run",
            str(ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco.yaml"),
            "--out",
            str(tmp_path / "r"),
            "--set",
            "outputs.figures=false",
        ],
        capture_output=True,
        text=True,
    )
    assert "Traceback" not in res.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    slip = s["metrics"]["slip"]
    if not s["completed"]:
        assert res.returncode == 1
        assert s["stop_reason"] in ("tipped_over", "near_singular_shape", "physics_unstable")
    for key in ("worst_wheel_lateral_rms_pct", "liftoff_fraction_max", "friction_use_max"):
        assert slip[key] is not None
    assert slip["worst_wheel_lateral_rms_pct"] > 1.0  # it does slip, a lot
    assert set(slip["wheels"]) == set(WHEEL_ORDER)
