"""The dm_control task and the Gymnasium environment (snakectl.envs)."""

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import dm_env
import gymnasium
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils
from hostile_cli import assert_bad_input, assert_exit, cli

import snakectl.envs as envs
from snakectl.envs.task import OBSERVATIONS, pose_error
from snakectl.io.errors import ScenarioError
from snakectl.io.loading import load_scenario
from snakectl.io.run import run_scenario, simulate_scenario
from snakectl.lie import se2

ROOT = Path(__file__).resolve().parents[1]
FAST = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_fast.yaml"


class TrackingEnvironmentTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's conformance tests, on one second of the paper's path."""

    def make_object_under_test(self):
        return envs.load(FAST, duration=0.25)  # paper seconds: 1 s at s = 4, 250 instants

    def make_action_sequence(self):
        # longer than an episode, so that its end (tip-over or the reference's end) is reached
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(300):
            yield rng.uniform(spec.minimum, spec.maximum) * 0.1


def test_the_tf_policy_reproduces_the_native_loop_over_10_s():
    """The TF law driving the environment gives the native MuJoCo closed loop of the same
    scenario, state for state, over its first 10 s (and so the same plant state at the end)."""
    overrides = {"duration": 2.5}  # paper seconds: the first row runs at s = 4
    scen = load_scenario(FAST, overrides)
    native, _, plant, _ = simulate_scenario(scen)
    assert native.completed and native.t[-1] == pytest.approx(10.0)
    env = envs.load(FAST, **overrides)
    policy = envs.tf_policy(env)
    ts = env.reset()
    states, outputs = [], []
    while True:
        states.append(env.physics.measurement().copy())
        action = policy(ts)
        outputs.append(policy.output.copy())
        if ts.last():
            break
        ts = env.step(action)
    assert ts.discount == 1.0  # a truncation at the reference's end, not a failure
    states, outputs = np.array(states), np.array(outputs)
    assert states.shape == native.state.shape
    assert np.abs(states - native.state).max() <= 1e-9
    assert np.abs(outputs - native.ctrl).max() <= 1e-9
    # every MuJoCo state variable, not only the measured ones
    d0, d1 = plant.data, env.physics.data
    assert np.abs(d0.qpos - d1.qpos).max() <= 1e-9
    assert np.abs(d0.qvel - d1.qvel).max() <= 1e-9
    np.testing.assert_allclose(env.physics.plant.slip_log(), plant.slip_log(), rtol=0, atol=1e-9)


def test_a_recorded_episode_has_the_native_runs_metrics(tmp_path):
    env = envs.load(FAST, duration=0.5)
    outcome = envs.record_episode(env, envs.tf_policy(env), tmp_path / "episode")
    native = run_scenario(load_scenario(FAST, {"duration": 0.5}), tmp_path / "native")
    assert outcome.summary["episode"]["policy"] == "tf"
    assert outcome.summary["episode"]["actions"] == env.task.n_steps - 1 == 500
    assert json.dumps(outcome.summary["metrics"], sort_keys=True) == json.dumps(
        native.summary["metrics"], sort_keys=True
    )
    for name in ("summary.json", "timeseries.npz", "recording.rrd"):
        assert (tmp_path / "episode" / name).is_file()
    a = np.load(tmp_path / "episode" / "timeseries.npz")
    b = np.load(tmp_path / "native" / "timeseries.npz")
    assert sorted(a.files) == sorted(b.files)
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key])


def test_an_episode_with_a_push_is_the_native_run_with_it(tmp_path):
    """MuJoCo-side perturbations act in an episode as in the native loop: a push on the same
    physics steps, the same impulse, the same run."""
    scenario = ROOT / "snakectl" / "scenarios" / "robust_push.yaml"
    overrides = {"duration": 0.5, "perturbations.pushes[0].t_s": 2.0, "perturbations.pushes[1].t_s": 6.0}
    env = envs.load(scenario, **overrides)
    episode = envs.record_episode(env, envs.tf_policy(env), tmp_path / "episode").summary
    native = run_scenario(load_scenario(scenario, overrides), tmp_path / "native").summary
    pushes = episode["perturbations"]["applied"]["plant"]["pushes"]
    assert [p["applied_s"] for p in pushes] == pytest.approx([0.2, 0.2])
    assert json.dumps(episode["perturbations"], sort_keys=True) == json.dumps(
        native["perturbations"], sort_keys=True
    )
    assert json.dumps(episode["metrics"], sort_keys=True) == json.dumps(native["metrics"], sort_keys=True)


#: Sensor noise, an actuation delay of 3 periods and a friction drawn for each wheel.
PERTURBED = {
    "duration": 0.5,
    "perturbations": {
        "sensor_noise": {"std": {"x": 0.01, "y": 0.01, "theta": 0.01, "phi": 0.005}},
        "delay": {"actuation_s": 0.012},
        "wheel_friction": [0.8, 1.2],
    },
}


def test_an_episode_draws_its_own_perturbations_and_the_tf_policy_is_the_native_run(tmp_path):
    """Domain randomisation is a scenario file: every perturbation acts in the environment, each
    reset draws a new realisation from its seed, and the TF policy's episode of seed s is the
    native run of ``seed: s``, bit for bit."""
    env = envs.load(FAST, **PERTURBED)
    draws = {}
    for seed in (11, 12, 11):
        env.task.next_episode_seed = seed
        ts = env.reset()
        draws.setdefault(seed, []).append(
            (env.physics.plant.wheel_friction.copy(), ts.observation["phi"].copy(), env.physics.phi())
        )
    (mu11, phi11, true11), (mu12, phi12, _) = draws[11][0], draws[12][0]
    assert not np.array_equal(mu11, mu12) and not np.array_equal(phi11, phi12)
    assert np.all((mu11 >= 0.8) & (mu11 <= 1.2)) and len(set(mu11.tolist())) == 6
    assert not np.array_equal(phi11, true11)  # the observation is what the noisy sensors read
    np.testing.assert_array_equal(draws[11][1][0], mu11)  # the same seed, the same realisation
    np.testing.assert_array_equal(draws[11][1][1], phi11)
    env.task.next_episode_seed = 11
    episode = envs.record_episode(env, envs.tf_policy(env), tmp_path / "episode").summary
    assert episode["episode"]["seed"] == 11
    native = run_scenario(load_scenario(FAST, {**PERTURBED, "seed": 11}), tmp_path / "native").summary
    assert native["perturbations"]["applied"]["plant"]["wheel_friction"] == dict(
        zip(episode["perturbations"]["applied"]["plant"]["wheel_friction"], mu11.tolist(), strict=True)
    )
    assert json.dumps(episode["metrics"], sort_keys=True) == json.dumps(native["metrics"], sort_keys=True)
    a = np.load(tmp_path / "episode" / "timeseries.npz")
    b = np.load(tmp_path / "native" / "timeseries.npz")
    assert sorted(a.files) == sorted(b.files) and "phi_dot_applied" in a.files
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_load_refuses_a_governed_scenario():
    with pytest.raises(ScenarioError) as info:
        envs.load(FAST, **{"governor.enabled": True, "time_scale": 8.0, "time_scale_ramp_s": 0.0})
    assert info.value.key == "governor"


def test_a_random_episode_is_recorded_up_to_its_stop(tmp_path):
    env = envs.load(FAST, duration=2.0)
    outcome = envs.record_episode(env, envs.random_policy(env, seed=1), tmp_path / "random")
    s = outcome.summary
    assert s["episode"]["policy"] == "random" and s["controller"] == "random"
    assert s["controller_variant"] is None
    assert s["episode"]["seed"] == 1 and s["episode"]["scale"] == 1.0
    assert not s["completed"] and s["stop_reason"] == "tipped_over"
    assert s["episode"]["actions"] < 2000
    assert (tmp_path / "random" / "summary.json").is_file()


def test_2000_random_steps_raise_no_mujoco_warning_and_no_nan():
    """The Menagerie idiom: random controls over the whole action range, episodes restarting as
    they end; a tip-over ends an episode, a MuJoCo warning or a non-finite state never happens."""
    env = envs.load(FAST, duration=2.0)
    spec = env.action_spec()
    rng = np.random.default_rng(0)
    ts = env.reset()
    episodes, failures = 1, []
    for _ in range(2000):
        ts = env.step(rng.uniform(spec.minimum, spec.maximum))
        for name, value in ts.observation.items():
            assert np.all(np.isfinite(value)), name
        assert np.isfinite(ts.reward) and 0.0 <= ts.reward <= 1.0
        assert not env.physics.data.warning.number.any()
        if ts.last():
            failure = env.physics.failure
            failures.append(None if failure is None else failure.reason)
            ts = env.reset()
            episodes += 1
    assert all(r in (None, "tipped_over") for r in failures), failures
    assert episodes > 1  # random joint rates of up to 40 rad/s tip the snake over


@pytest.mark.full
def test_gymnasium_check_env_and_an_rgb_array_frame(tmp_path):
    """Gymnasium's checker, rendering included, in a fresh interpreter: MuJoCo's OpenGL back end
    is chosen at its first import (EGL here, no display)."""
    code = textwrap.dedent(
        f"""
        import warnings
        import numpy as np, gymnasium
        from gymnasium.utils.env_checker import check_env
        import snakectl.envs
        env = gymnasium.make("snakectl/Tracking-v0", scenario={str(FAST)!r}, duration=0.25,
                             render_mode="rgb_array")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
        env.reset(seed=0)
        frame = env.render()
        np.save({str(tmp_path / "frame.npy")!r}, frame)
        print("\\n".join(str(w.message) for w in caught))
        """
    )
    run = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "MUJOCO_GL": "egl"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    # the checker's only remarks are its advice on unbounded observations and an unnormalised box
    for line in filter(None, run.stdout.splitlines()):
        assert "infinity" in line or "symmetric and normalized" in line, line
    frame = np.load(tmp_path / "frame.npy")
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # a scene, not a blank image


def test_the_gymnasium_env_matches_the_dm_control_env():
    gym_env = gymnasium.make("snakectl/Tracking-v0", scenario=str(FAST), duration=0.25)
    dm = envs.load(FAST, duration=0.25)
    obs, _ = gym_env.reset(seed=0)
    ts = dm.reset()
    assert set(obs) == {name for name, _, _ in OBSERVATIONS}
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = rng.uniform(-1.0, 1.0, 2)
        obs, reward, terminated, truncated, _ = gym_env.step(a)
        ts = dm.step(a)
        for name in obs:
            np.testing.assert_array_equal(obs[name], ts.observation[name])
        assert reward == ts.reward and not terminated and not truncated


def test_observation_and_action_specs():
    env = envs.load(FAST, duration=0.25)
    spec = env.action_spec()
    np.testing.assert_array_equal(spec.minimum, [-40.0, -40.0])  # the actuators' ctrlrange
    np.testing.assert_array_equal(spec.maximum, [40.0, 40.0])
    assert env.control_timestep() == pytest.approx(0.004)  # 250 Hz: 4 physics steps of 1 ms
    obs_spec = env.observation_spec()
    assert {k: v.shape for k, v in obs_spec.items()} == {name: (n,) for name, n, _ in OBSERVATIONS}
    ts = env.reset()
    assert ts.step_type == dm_env.StepType.FIRST
    # an action beyond the range enters the command filter as given (as a native command does);
    # MuJoCo holds the servos' ctrl within the range
    env.step(np.array([1e3, -1e3]))
    np.testing.assert_array_equal(env.physics._command, [1e3, -1e3])
    ctrl = env.physics.data.ctrl[env.physics.plant.index.phi_actuator]
    assert np.all(np.abs(env.physics.data.actuator_force) <= 300.0)
    assert ctrl.shape == (2,)


def test_a_non_finite_action_ends_the_episode_and_a_wrong_shape_is_refused():
    env = envs.load(FAST, duration=0.25)
    env.reset()
    ts = env.step(np.array([0.1, np.nan]))
    assert ts.last() and ts.discount == 0.0
    assert env.physics.failure.reason == "non_finite"
    env.reset()
    assert env.physics.failure is None
    for bad in (0.1, np.zeros(1), np.zeros(3)):
        with pytest.raises(ValueError, match=r"shape \(2,\)"):
            env.step(bad)


def test_the_tf_policy_is_one_command_per_instant_and_refuses_what_it_cannot_drive():
    env = envs.load(FAST, duration=0.25)
    policy = envs.tf_policy(env)
    with pytest.raises(RuntimeError, match="reset"):
        policy(None)
    ts = env.reset()
    a = policy(ts)
    np.testing.assert_array_equal(policy(ts), a)  # the controller moved on once
    ts = env.step(a)
    assert not np.array_equal(policy(ts), a)
    gym_env = gymnasium.make("snakectl/Tracking-v0", scenario=str(FAST), duration=0.25)
    with pytest.raises(ValueError, match="rad/s"):
        envs.tf_policy(gymnasium.wrappers.RescaleAction(gym_env, -1.0, 1.0))
    with pytest.raises(TypeError, match="not a snakectl environment"):
        envs.tf_policy(object())


def test_two_long_episodes_in_a_row_are_the_native_run():
    """Past the reference's first chunk of samples (16 384 instants), and again after an
    abandoned episode: the environment is reset to the same run each time."""
    overrides = {"duration": 16.0}  # paper seconds: 64 s, 17 951 instants
    scen = load_scenario(FAST, overrides)
    native, _, plant, _ = simulate_scenario(scen)
    assert native.t.size > 16384
    env = envs.load(FAST, **overrides)
    policy = envs.tf_policy(env)
    ts = env.reset()
    for _ in range(100):  # an abandoned episode
        ts = env.step(policy(ts))
    for _ in range(2):
        ts = env.reset()
        states = []
        while True:
            states.append(env.physics.measurement().copy())
            action = policy(ts)
            if ts.last():
                break
            ts = env.step(action)
        np.testing.assert_array_equal(np.array(states), native.state)
        np.testing.assert_array_equal(env.physics.data.qpos, plant.data.qpos)


def test_a_limited_servo_is_the_native_run_too(tmp_path):
    """With the servos' control range below the TF law's commands, the environment passes the
    command to the plant's filter unclipped, as the native loop does."""
    overrides = {"duration": 7.0, "plant.ctrl_limit": 0.6}
    env = envs.load(FAST, **overrides)
    assert env.action_spec().maximum.tolist() == [0.6, 0.6]
    episode = envs.record_episode(env, envs.tf_policy(env), tmp_path / "episode")
    native = run_scenario(load_scenario(FAST, overrides), tmp_path / "native")
    commands = np.load(tmp_path / "episode" / "timeseries.npz")["phi_dot_cmd"]
    assert np.abs(commands).max() > 0.6  # the law asked for more than the servos give
    assert json.dumps(episode.summary["metrics"], sort_keys=True) == json.dumps(
        native.summary["metrics"], sort_keys=True
    )


def test_a_plain_callable_is_recorded_from_either_interface(tmp_path):
    dm = envs.load(FAST, duration=0.25)
    got = envs.record_episode(dm, lambda ts: np.zeros(2), tmp_path / "dm").summary
    assert got["controller"] == "<lambda>" and got["episode"]["actions"] == 250
    seen = []

    def still(obs):
        seen.append(sorted(obs))
        return np.array([0.0, 0.0])

    gym_env = gymnasium.make("snakectl/Tracking-v0", scenario=str(FAST), duration=0.25)
    got = envs.record_episode(gym_env, still, tmp_path / "gym").summary
    assert got["completed"] and got["controller"] == "still"
    assert seen[0] == sorted(name for name, _, _ in OBSERVATIONS)  # observations, not TimeSteps
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        envs.record_episode(dm, lambda ts: np.zeros(3), tmp_path / "bad")


def test_the_physics_refuses_copies_and_a_plant_copy_steps_its_own_data():
    import copy

    env = envs.load(FAST, duration=0.25)
    env.reset()
    with pytest.raises(TypeError, match="cannot be copied"):
        env.physics.copy()
    with pytest.raises(TypeError, match="cannot be copied"):
        copy.deepcopy(env.physics)
    plant = env.physics.plant
    env.step(np.array([0.5, -0.5]))
    twin = copy.deepcopy(plant)
    before = plant.data.qpos.copy()
    twin.step(np.array([0.5, -0.5]), 0.004)
    np.testing.assert_array_equal(plant.data.qpos, before)  # the original did not move
    assert not np.array_equal(twin.data.qpos, before)
    assert np.shares_memory(twin._warning_counts, twin.data.warning.number)


def test_pose_error_is_the_group_error(rng):
    for _ in range(50):
        g, g_r = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        e = pose_error(g, g_r)
        ref = se2.compose(se2.inverse(g_r), g)
        np.testing.assert_allclose(e[:2], ref[:2], atol=1e-12)
        assert math.isclose(math.remainder(e[2] - ref[2], 2 * math.pi), 0.0, abs_tol=1e-12)
        assert -math.pi <= e[2] <= math.pi
        np.testing.assert_allclose(pose_error(g, g), 0.0, atol=1e-15)


def test_the_reward_is_one_on_the_reference_and_falls_with_the_error():
    env = envs.load(FAST, duration=0.25)
    env.reset()
    task, physics = env.task, env.physics
    obs = task.observation_of(physics)
    e = pose_error(obs.g, obs.g_r)
    assert math.hypot(e[0], e[1]) < 0.1 and abs(e[2]) < 0.1  # the paper's start: on the reference
    assert task.get_reward(physics) == 1.0
    # the same reward from the two tolerance factors, recomputed from the definition
    from dm_control.utils import rewards

    for dx, dth in ((0.5, 0.0), (1.1, 0.3), (0.0, 1.0), (2.0, 2.0)):
        task._cached = (task._cached[0], obs, np.array([dx, 0.0, dth]))
        pos = rewards.tolerance(dx, bounds=(0, 0.1), margin=1.0, sigmoid="gaussian", value_at_margin=0.1)
        head = rewards.tolerance(
            dth, bounds=(0, 0.1), margin=math.pi / 2, sigmoid="gaussian", value_at_margin=0.1
        )
        assert task.get_reward(physics) == pytest.approx(pos * (1 + head) / 2, abs=1e-15)


def test_named_accessors_agree_with_the_measurement():
    env = envs.load(FAST, duration=0.25)
    env.reset()
    physics = env.physics
    g = physics.pose()
    mid = physics.segment_poses()["mid"]
    np.testing.assert_allclose(mid[:2], g[:2], atol=1e-12)  # R_c's origin is the mid body's
    gamma = physics.plant.gamma
    assert math.isclose(math.remainder(mid[2] + gamma - g[2], 2 * math.pi), 0.0, abs_tol=1e-9)
    contacts = physics.wheel_contacts()
    loads = np.array([c["normal_n"] for c in contacts.values()])
    assert len(contacts) == 6 and np.all(loads > 0)
    assert loads.sum() == pytest.approx(physics.plant.weight_n, rel=0.01)  # settled at rest
    assert max(abs(c["lateral_slip_m_s"]) for c in contacts.values()) < 1e-3


@pytest.mark.parametrize(
    ("scenario", "overrides", "key"),
    [
        ("paper_section5.yaml", {}, "plant.type"),
        ("paper_section5_mujoco.yaml", {"control_mode": "continuous"}, "control_mode"),
    ],
)
def test_load_refuses_what_it_cannot_run(scenario, overrides, key):
    with pytest.raises(ScenarioError) as info:
        envs.load(ROOT / "snakectl" / "scenarios" / scenario, **overrides)
    assert info.value.key == key
    assert scenario in str(info.value)


@pytest.mark.full
def test_the_episode_command(tmp_path):
    """``snakectl episode``: the TF law's episode completes (exit 0), a random one stops (exit 1,
    its folder and summary kept), a kinematic scenario is bad input (exit 2, nothing written)."""
    r = cli(tmp_path, "episode", str(FAST), "--set", "duration=0.25", "--out", "tf")
    assert_exit(r, 0)
    assert "250 actions of the tf policy" in r.stdout
    summary = json.loads((tmp_path / "tf" / "summary.json").read_text())
    assert summary["completed"] and summary["episode"]["policy"] == "tf"
    r = cli(tmp_path, "episode", str(FAST), "--policy", "random", "--seed", "2", "--out", "random")
    assert_exit(r, 1)
    summary = json.loads((tmp_path / "random" / "summary.json").read_text())
    assert not summary["completed"] and summary["episode"]["policy"] == "random"
    r = cli(tmp_path, "episode", str(ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"), "--out", "bad")
    assert_bad_input(r, "paper_section5.yaml", "plant.type")
    assert not (tmp_path / "bad").exists()
    r = cli(tmp_path, "episode", str(FAST), "--scale", "0.5", "--out", "scale")
    assert_bad_input(r, "--scale")
    r = cli(tmp_path, "episode", str(FAST), "--policy", "random", "--scale", "2", "--out", "scale")
    assert_bad_input(r, "--scale")
    r = cli(tmp_path, "episode", str(FAST), "--seed", "3", "--out", "scale")
    assert_bad_input(r, "--seed")
    assert not (tmp_path / "scale").exists()
