"""The perturbation channel, and the link length L of the snake.

* The ``perturbations:`` block (:mod:`snakectl.sim.channel`): an all-zero block is the identity
  bit for bit; sensor noise is deterministic in the seed and has the requested statistics;
  delays are exact FIFOs of whole control periods; actuator limits hold at every instant and do
  nothing within them; bad blocks are refused by ``snakectl validate``.
* The link length: the L-snake (plant and controller agreeing) is the paper's snake under the
  dilation ``(x, y, theta) -> (L x, L y, theta)``, to rounding, in both control modes; the joint
  rates of :func:`~snakectl.kinematics.snake.phi_rate` keep every axle of an L-snake rolling; a
  0.7 m snake on the paper's reference behaves as the paper says, and a controller that believes
  the wrong L does measurably worse.

Runs are the shipped scenarios shortened with ``load_scenario`` overrides (as ``--set`` does);
the open-loop undulation runs on the kinematic plant with ``k_phi = 0``, so that its commands
depend on nothing the sensors read.
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from snakectl.analysis.metrics import OnlineMetrics
from snakectl.io.loading import load_scenario
from snakectl.io.run import build_plant, simulate_scenario
from snakectl.kinematics.snake import A_phi, body_velocity, det_A_phi, g_rate, phi_rate, segment_poses
from snakectl.plants.base import M_PHI, STATE_SIZE
from snakectl.sim import simulate
from snakectl.sim.channel import Channel, PerturbationSpec

from conftest import random_shapes

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
UNDULATION = ROOT / "snakectl" / "scenarios" / "undulation_open_loop.yaml"
EXIT_BAD_INPUT = 2
#: The short snake of the link-length tests, m.
L_SHORT = 0.7


# --------------------------------------------------------------------------- helpers


def paper(overrides: dict | None = None, duration: float = 20.0, control_rate_hz: float = 1000.0):
    """paper_section5 in zoh mode, shortened, with more overrides on top."""
    ov = {
        "control_mode": "zoh",
        "duration": duration,
        "control_rate_hz": control_rate_hz,
        "outputs.figures": False,
    }
    ov.update(overrides or {})
    return load_scenario(PAPER, ov)


def undulation(overrides: dict | None = None):
    """The open-loop undulation on the kinematic plant, 20 s at 1 kHz (20001 instants: more than
    one chunk of the loop), with no joint-angle correction: its commands read nothing."""
    ov = {
        "plant": {"type": "kinematic"},
        "expect": [],
        "duration": 20.0,
        "control_rate_hz": 1000.0,
        "controller.k_phi": 0.0,
    }
    ov.update(overrides or {})
    return load_scenario(UNDULATION, ov)


def metric_rows(scen):
    """The metric windows of a run, as ``run_scenario`` makes them."""
    return [(a, min(b, scen.duration + scen.dt)) for a, b in scen.rows if a < scen.duration]


def run(scen):
    """The scenario's run as ``snakectl run`` does it, and its metrics block."""
    om = OnlineMetrics(metric_rows(scen))
    result, initial, _, _ = simulate_scenario(scen, on_chunk=om)
    return result, initial, om.result()


def run_with(scen, reference=None, channel=None, alpha0=None):
    """The scenario's plant and controller through :func:`simulate` directly: with a given
    reference, a given channel, and alpha(0) forced to ``alpha0`` after the controller's reset."""
    plant = build_plant(scen)
    controller = scen.build_controller()
    if alpha0 is not None:
        reset = controller.reset

        def pinned(obs):
            info = reset(obs)
            controller.set_alpha(alpha0)
            return info

        controller.reset = pinned
    om = OnlineMetrics(metric_rows(scen))
    result, initial = simulate(
        plant,
        controller,
        scen.reference() if reference is None else reference,
        scen.dt,
        scen.n_steps,
        mode=scen.spec.control_mode,
        stop=scen.spec.stop,
        on_chunk=om,
        channel=channel,
    )
    return result, initial, om.result()


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "snakectl.cli", *args], capture_output=True, text=True, cwd=ROOT, timeout=600
    )


def assert_refused(proc: subprocess.CompletedProcess, file: str, key: str, *expect: str) -> None:
    """Exit 2, no traceback, one short paragraph naming the file and the key, with a fix."""
    err = proc.stderr
    shown = f"exit {proc.returncode}\n--- stdout ---\n{proc.stdout}\n--- stderr ---\n{err}"
    assert proc.returncode == EXIT_BAD_INPUT, shown
    assert "Traceback" not in proc.stdout + err, shown
    assert file in err, shown
    assert f"'{key}'" in err, shown
    for s in expect:
        assert s in err, shown
    assert "Fix:" in err, shown
    text = err.strip()
    assert text and "\n\n" not in text and len(text.splitlines()) <= 3, shown
    assert "valid" not in proc.stdout, shown


def write_scenario(tmp_path: Path, source: Path, changes: dict) -> Path:
    data = yaml.safe_load(source.read_text())
    data.update(copy.deepcopy(changes))
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# --------------------------------------------------------------------------- 1. the identity


def test_an_all_zero_channel_passes_measurements_and_commands_exactly(rng):
    dt = 1e-3
    ch = Channel(PerturbationSpec(), dt, seed=7)
    assert ch.measurement_periods == 0 and ch.actuation_periods == 0
    true0 = rng.normal(size=STATE_SIZE) * 10.0 ** rng.uniform(-6, 6, size=STATE_SIZE)
    np.testing.assert_array_equal(ch.start(true0), true0)
    seen, applied = np.empty(STATE_SIZE), np.empty(2)
    for k in range(500):
        true = true0 if k == 0 else rng.normal(size=STATE_SIZE) * 10.0 ** rng.uniform(-6, 6, size=STATE_SIZE)
        ch.measure(true, seen)
        np.testing.assert_array_equal(seen, true)
        # large steps and large values: no limit of any size is applied
        cmd = rng.normal(size=2) * 10.0 ** rng.uniform(-8, 8, size=2)
        ch.actuate(cmd, applied)
        np.testing.assert_array_equal(applied, cmd)


def test_zero_perturbations_are_bit_identical_to_none():
    """No block, an empty block, and an all-zero channel forced through the Python loop."""
    plain = paper()
    empty = paper({"perturbations": {}})
    assert plain.channel() is None and empty.channel() is None  # both take the unperturbed loop
    a, ia, ma = run(plain)
    b, ib, mb = run(empty)
    identity = Channel(PerturbationSpec(), plain.dt, plain.spec.seed)
    c, ic, mc = run_with(plain, channel=identity)
    assert a.completed and b.completed and c.completed
    assert a.perturbed is None and c.perturbed is not None
    assert a.t.size == c.t.size == plain.n_steps > 16384  # more than one chunk of the loop
    for other in (b, c):
        np.testing.assert_array_equal(a.g, other.g)
        np.testing.assert_array_equal(a.phi, other.phi)
        np.testing.assert_array_equal(a.phi_dot, other.phi_dot)
        np.testing.assert_array_equal(a.z, other.z)
        np.testing.assert_array_equal(a.ctrl, other.ctrl)
    # the channel's records: the true z, what the controller read and what the actuators held
    np.testing.assert_array_equal(c.z, c.z_measured)
    np.testing.assert_array_equal(c.perturbed["measured"], c.state)
    np.testing.assert_array_equal(c.applied, c.command)
    assert ma == mb
    assert {k: mc[k] for k in ma} == ma
    assert set(mc) - set(ma) == {"phi_dot_applied_abs_max_rad_s", "phi_dot_applied_slew_max_rad_s2"}
    assert mc["phi_dot_applied_abs_max_rad_s"] == ma["phi_dot_abs_max_rad_s"]
    slew = np.abs(np.diff(a.command, axis=0)) / np.diff(a.t)[:, None]
    assert mc["phi_dot_applied_slew_max_rad_s2"] == float(slew.max())
    assert ia == ib
    assert {k: ic[k] for k in ia} == ia
    assert ic["g0_measured"] == ia["g0"] and ic["phi0_measured"] == ia["phi0"]


# --------------------------------------------------------------------------- 2. sensor noise

NOISE_STD = {"x": 0.0, "y": 0.02, "theta": 0.005, "phi": [0.003, 0.004], "phi_dot": 0.05}
NOISE_BIAS = {"x": 0.1, "y": -0.05, "theta": 0.02, "phi": [0.01, -0.02], "phi_dot": 0.3}
#: The same in the measurement's layout (x, y, theta, phi1, phi2, phi1_dot, phi2_dot).
STD_VEC = np.array([0.0, 0.02, 0.005, 0.003, 0.004, 0.05, 0.05])
BIAS_VEC = np.array([0.1, -0.05, 0.02, 0.01, -0.02, 0.3, 0.3])


def noisy(seed: int, **sensor):
    block = {"sensor_noise": {"std": NOISE_STD, "bias": NOISE_BIAS, **sensor}}
    return undulation({"seed": seed, "perturbations": block})


def test_sensor_noise_is_deterministic_in_the_seed():
    a, _, _ = run(noisy(3))
    b, _, _ = run(noisy(3))
    c, _, _ = run(noisy(4))
    for k in ("measured", "applied"):
        np.testing.assert_array_equal(a.perturbed[k], b.perturbed[k])
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)
    # another seed: other measurements of the same true motion (the gait reads nothing)
    np.testing.assert_array_equal(c.state[0], a.state[0])
    np.testing.assert_array_equal(c.state, a.state)
    noisy_cols = STD_VEC > 0
    differs = a.perturbed["measured"][:, noisy_cols] != c.perturbed["measured"][:, noisy_cols]
    assert differs.mean() > 0.99
    # a noise-free component is the same under any seed
    np.testing.assert_array_equal(a.perturbed["measured"][:, 0], c.perturbed["measured"][:, 0])


def test_sensor_noise_closed_loop_is_deterministic_in_the_seed():
    """Through the TF law the noise moves the snake: the same seed the same run, another another."""
    block = {"sensor_noise": {"std": {"x": 0.005, "y": 0.005, "theta": 0.002, "phi": 0.002}}}
    a, ia, ma = run(paper({"seed": 11, "perturbations": block}, duration=10.0, control_rate_hz=500.0))
    b, ib, mb = run(paper({"seed": 11, "perturbations": block}, duration=10.0, control_rate_hz=500.0))
    c, ic, _ = run(paper({"seed": 12, "perturbations": block}, duration=10.0, control_rate_hz=500.0))
    assert a.completed and c.completed
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.z, b.z)
    np.testing.assert_array_equal(a.perturbed["measured"], b.perturbed["measured"])
    assert ma == mb and ia == ib
    assert ic["g0"] == ia["g0"] and ic["phi0"] == ia["phi0"]  # the same true initial state
    assert ic["g0_measured"] != ia["g0_measured"]
    assert not np.array_equal(a.perturbed["measured"], c.perturbed["measured"])
    assert np.abs(a.g - c.g).max() > 1e-6  # the noise is fed back: the motion differs
    # z (of the true state) and z_measured (what the controller computed) differ under noise
    assert np.abs(a.z - a.z_measured).max() > 1e-4


def test_sensor_noise_has_the_requested_bias_and_std():
    """Sample mean and standard deviation of measured - true over 20001 instants, each within 5
    standard errors of its estimator; the draws are uncorrelated in time and across sensors."""
    r, _, _ = run(noisy(5))
    e = r.perturbed["measured"] - r.state
    n = e.shape[0]
    assert n == 20001
    mean, std = e.mean(axis=0), e.std(axis=0, ddof=1)
    for i in range(STATE_SIZE):
        if STD_VEC[i] == 0.0:  # bias only: measured = true + b to rounding
            scale = 1.0 + np.abs(r.state[:, i]).max()
            np.testing.assert_allclose(e[:, i], BIAS_VEC[i], rtol=0, atol=1e-13 * scale)
            continue
        se_mean = STD_VEC[i] / math.sqrt(n)
        se_std = STD_VEC[i] / math.sqrt(2 * (n - 1))
        assert abs(mean[i] - BIAS_VEC[i]) < 5 * se_mean, (i, mean[i], BIAS_VEC[i])
        assert abs(std[i] - STD_VEC[i]) < 5 * se_std, (i, std[i], STD_VEC[i])
    w = (e[:, STD_VEC > 0] - mean[STD_VEC > 0]) / std[STD_VEC > 0]
    lag1 = (w[1:] * w[:-1]).mean(axis=0)
    assert np.all(np.abs(lag1) < 5 / math.sqrt(n)), lag1
    corr = np.corrcoef(w, rowvar=False)
    off = corr[~np.eye(corr.shape[0], dtype=bool)]
    assert np.all(np.abs(off) < 5 / math.sqrt(n)), corr


def test_phi_resolution_quantises_the_measured_joint_angles_only():
    q = 0.01
    exact, _, _ = run(undulation({"perturbations": {"sensor_noise": {"bias": NOISE_BIAS}}}))
    r, _, _ = run(undulation({"perturbations": {"sensor_noise": {"bias": NOISE_BIAS, "phi_resolution": q}}}))
    np.testing.assert_array_equal(r.state, exact.state)  # the gait reads nothing
    m, s = r.perturbed["measured"], exact.perturbed["measured"]  # s: true + bias, unquantised
    phi = m[:, M_PHI : M_PHI + 2]
    steps = phi / q
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    err = phi - s[:, M_PHI : M_PHI + 2]
    assert np.abs(err).max() <= q / 2 + 1e-12
    assert np.abs(err).max() > 0.4 * q  # it does round
    assert np.unique(np.round(steps[:, 0])).size > 20  # the gait sweeps many steps
    others = [i for i in range(STATE_SIZE) if not M_PHI <= i < M_PHI + 2]
    np.testing.assert_array_equal(m[:, others], s[:, others])
    # with noise too, every measured angle is on the grid
    rn, _, _ = run(noisy(9, phi_resolution=q))
    steps = rn.perturbed["measured"][:, M_PHI : M_PHI + 2] / q
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- 3. delays


def test_delays_shift_the_sequences_by_whole_periods():
    """Actuation delay 10 periods, measurement delay 6, on the open-loop gait (1 kHz, 20001
    instants: the FIFOs cross a chunk boundary of the loop)."""
    da, dm = 10, 6
    base, _, _ = run(undulation())
    scen = undulation({"perturbations": {"delay": {"actuation_s": da * 1e-3, "measurement_s": dm * 1e-3}}})
    ch = scen.channel()
    assert (ch.actuation_periods, ch.measurement_periods) == (da, dm)
    r, _, m = run(scen)
    assert r.completed and r.t.size == 20001
    cmd, applied, measured = r.command, r.applied, r.perturbed["measured"]
    # the gait's commands are those of the undelayed run; each reaches the actuators da later
    np.testing.assert_array_equal(cmd, base.command)
    np.testing.assert_array_equal(applied[da:], cmd[:-da])
    np.testing.assert_array_equal(applied[:da], 0.0)
    # the plant held what the actuators applied (the kinematic plant reports it as phi_dot)
    np.testing.assert_array_equal(r.phi_dot[1:], applied[:-1])
    # the controller read the measurement of dm periods ago; before t = 0 the snake rested
    np.testing.assert_array_equal(measured[dm:], r.state[:-dm])
    np.testing.assert_array_equal(measured[:dm], np.broadcast_to(r.state[0], (dm, STATE_SIZE)))
    assert not np.array_equal(measured, r.state)
    assert m["phi_dot_applied_abs_max_rad_s"] == float(np.abs(applied).max())


def test_a_delay_that_is_not_whole_periods_is_refused(tmp_path):
    path = write_scenario(
        tmp_path,
        PAPER,
        {
            "control_mode": "zoh",
            "control_rate_hz": 1000.0,
            "perturbations": {"delay": {"actuation_s": 0.0025}},
        },
    )
    assert_refused(run_cli("validate", str(path)), str(path), "perturbations.delay.actuation_s", "0.0025")


def test_a_measurement_delay_set_on_the_command_line_that_is_not_whole_periods_is_refused():
    proc = run_cli(
        "validate",
        str(PAPER),
        "--set",
        "control_mode=zoh",
        "--set",
        "control_rate_hz=400",
        "--set",
        "perturbations.delay.measurement_s=0.006",
    )
    assert_refused(proc, str(PAPER), "perturbations.delay.measurement_s", "--set")


# --------------------------------------------------------------------------- 4. actuator limits


def test_actuator_limits_hold_at_every_instant():
    rate, slew = 4.0, 30.0
    scen = paper({"perturbations": {"actuator": {"rate_limit_rad_s": rate, "slew_limit_rad_s2": slew}}})
    step = slew * scen.dt
    r, _, m = run(scen)
    assert r.completed
    cmd, u = r.command, r.applied
    prev = np.vstack([np.zeros((1, 2)), u[:-1]])  # the actuators rest before t = 0
    # the commands ask for more than the actuators give
    assert np.abs(cmd).max() > 1.5 * rate
    assert (np.abs(np.diff(cmd, axis=0)) > step).any()
    # both limits hold at every instant
    assert np.abs(u).max() <= rate
    assert np.abs(u - prev).max() <= step + 1e-12
    # and are active
    at_rate = np.abs(u) == rate
    at_slew = np.abs(np.abs(u - prev) - step) <= 1e-12
    assert at_rate.sum() > 50 and at_slew.sum() > 50, (at_rate.sum(), at_slew.sum())
    # within the limits the command passes exactly
    inside = (np.abs(cmd) <= rate) & (np.abs(cmd - prev) <= step)
    assert inside.mean() > 0.9
    np.testing.assert_array_equal(u[inside], cmd[inside])
    assert np.all(u[~inside] != cmd[~inside])
    # the plant held the applied rates, and the metrics report them
    np.testing.assert_array_equal(r.phi_dot[1:], u[:-1])
    assert m["phi_dot_applied_abs_max_rad_s"] == rate
    assert m["phi_dot_applied_slew_max_rad_s2"] <= slew * (1 + 1e-9)
    assert m["phi_dot_abs_max_rad_s"] == float(np.abs(cmd).max())


def test_slew_then_saturation_on_a_step_command():
    """A step of 10 rad/s against a slew of 100 rad/s^2 (1 rad/s per 10 ms period) and a rate
    limit of 4.5: the ramp 1, 2, 3, 4, 4.5, 4.5; then a step down to -10 ramps down by 1 from 4.5."""
    spec = PerturbationSpec.model_validate(
        {"actuator": {"rate_limit_rad_s": 4.5, "slew_limit_rad_s2": 100.0}}
    )
    ch = Channel(spec, 0.01, seed=0)
    ch.start(np.zeros(STATE_SIZE))
    out = np.empty(2)
    got = []
    for c in [10.0] * 6 + [-10.0] * 3:
        ch.actuate(np.array([c, -c]), out)
        got.append(out.copy())
    got = np.array(got)
    want = np.array([1.0, 2.0, 3.0, 4.0, 4.5, 4.5, 3.5, 2.5, 1.5])
    np.testing.assert_allclose(got[:, 0], want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], -want, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- 5. link length


def _dilate_row(row: dict, s: float) -> dict:
    """A table row with its linear parts (v_r1, v_r2 and their slopes) multiplied by s."""
    out = dict(row)
    out["v"] = [row["v"][0] * s, row["v"][1] * s, row["v"][2]]
    if "dv_dt" in row:
        out["dv_dt"] = [row["dv_dt"][0] * s, row["dv_dt"][1] * s, row["dv_dt"][2]]
    return out


#: A reference whose shape eta_r of (36) is the nominal one at every instant (each row has v_r1
#: = 0 or theta_r_dot = 0, so rho = 0), with every other kind of row: rest, forward motion with
#: a linear speed ramp, turn in place with an angular ramp, lateral motion with a ramp, reversing.
STRAIGHT_TABLE = [
    {"t0": 0.0, "t1": 3.0, "v": [0.0, 0.0, 0.0]},
    {"t0": 3.0, "t1": 8.0, "v": [0.6, 0.0, 0.0], "dv_dt": [0.05, 0.0, 0.0]},
    {"t0": 8.0, "t1": 12.0, "v": [0.0, 0.0, 0.4], "dv_dt": [0.0, 0.0, -0.02]},
    {"t0": 12.0, "t1": 16.0, "v": [0.0, -0.5, 0.0], "dv_dt": [0.0, 0.03, 0.0]},
    {"t0": 16.0, "t1": 20.0, "v": [-0.8, 0.0, 0.0]},
]
PAPER_TABLE = yaml.safe_load(PAPER.read_text())["reference"]["table"]
#: Reference origin, initial pose and shape of the L-snake (off the reference and off nominal).
G_REF0 = [0.4, -0.3, 0.2]
G_INIT = [0.35, -0.21, 0.3]
PHI_INIT = [1.9, -2.2]


def snake_world(table, length: float, mode: str, scale: float, duration: float, rate: float, **extra):
    """paper_section5 for a snake of link length ``length`` on ``table``, with every length of
    the reference and the initial pose multiplied by ``scale``: rows, g0, initial g, and beta
    (m/s)^2 by scale^2 (``scale = 1/L`` for the unit snake's view of an L-snake's world)."""
    s = scale
    ov = {
        "control_mode": mode,
        "duration": duration,
        "control_rate_hz": rate,
        "outputs.figures": False,
        "expect": [],
        "plant.link_length": length,
        "reference.table": [_dilate_row(r, s) for r in table],
        "reference.g0": [G_REF0[0] * s, G_REF0[1] * s, G_REF0[2]],
        "reference.beta": 0.01 * s * s,
        "initial.g": [G_INIT[0] * s, G_INIT[1] * s, G_INIT[2]],
        "initial.phi": PHI_INIT,
        **extra,
    }
    return load_scenario(PAPER, ov)


def dilation_deviation(a, b, length: float) -> dict:
    """How far run a (the L-snake) is from run b (the unit snake) seen through the dilation."""
    return {
        "z_xy": float(np.abs(a.z[:, :2] - length * b.z[:, :2]).max()),
        "z_theta_eta": float(np.abs(a.z[:, 2:] - b.z[:, 2:]).max()),
        "phi": float(np.abs(a.phi - b.phi).max()),
        "theta": float(np.abs(a.g[:, 2] - b.g[:, 2]).max()),
        "xy": float(np.abs(a.g[:, :2] - length * b.g[:, :2]).max()),
    }


@pytest.mark.parametrize("mode", ["zoh", "continuous"])
def test_the_L_snake_is_the_paper_snake_under_the_dilation(mode):
    """plant.link_length 0.7 (the controller believing it) on a reference R, against the paper's
    snake on R with its lengths divided by L: the same z (its position part times L), shape and
    heading, to rounding, at every instant.

    alpha(0) of the unit snake is given to both: the argmin of ||z(0)|| of
    :func:`~snakectl.control.tf.law.initial_alpha` weighs z_g's position part in metres, which
    the dilation does not preserve, so the two resets pick different minimisers (theta3(0)
    -0.0105 against -0.0037 here, and the runs then differ by 0.1 rad of shape): a property of
    the initialisation, not of the law."""
    L = L_SHORT
    short = snake_world(STRAIGHT_TABLE, L, mode, 1.0, 20.0, 500.0)
    unit = snake_world(STRAIGHT_TABLE, 1.0, mode, 1.0 / L, 20.0, 500.0)
    assert short.controller_spec().link_length == L and short.believed_geometry()[0] == L
    assert unit.controller_spec().link_length == 1.0
    b, ib, _ = run_with(unit)
    a, _, _ = run_with(short, alpha0=ib["alpha0"])
    assert a.completed and b.completed
    np.testing.assert_allclose(a.ref.g_r[:, :2], L * b.ref.g_r[:, :2], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.ref.eta_r, b.ref.eta_r)
    dev = dilation_deviation(a, b, L)
    print(f"\n{mode}: deviation from the dilated unit snake {dev}")
    assert max(dev.values()) < 1e-9, dev
    np.testing.assert_allclose(a.command, b.command, rtol=0, atol=1e-8)
    # not a trivial agreement: the motion is large against the tolerance
    assert np.ptp(a.phi, axis=0).min() > 0.3 and np.ptp(a.g[:, 2]) > 1.0
    assert np.abs(a.z).max() > 1e-2


@pytest.mark.parametrize(("variant", "mode"), [("section5", "zoh"), ("full", "zoh"), ("full", "continuous")])
def test_the_L_snake_is_the_paper_snake_under_the_dilation_on_the_paper_table(variant, mode):
    """The whole of the paper's table (turns, eta_r ramps and jumps), 60 s: the eta_r_dot terms of
    the ``full`` law and the turning rows, where the L-snake's reference shape takes the
    curvature in units of L."""
    L = L_SHORT
    extra = {"controller.variant": variant}
    short = snake_world(PAPER_TABLE, L, mode, 1.0, 60.0, 500.0, **extra)
    unit = snake_world(PAPER_TABLE, 1.0, mode, 1.0 / L, 60.0, 500.0, **extra)
    b, ib, _ = run_with(unit)
    a, _, _ = run_with(short, alpha0=ib["alpha0"])
    assert a.completed and b.completed
    np.testing.assert_allclose(a.ref.eta_r, b.ref.eta_r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.ref.eta_r_dot, b.ref.eta_r_dot, rtol=0, atol=1e-12)
    assert np.ptp(a.ref.eta_r[:, 0]) > 0.5 and np.abs(a.ref.eta_r_dot).max() > 0.01
    dev = dilation_deviation(a, b, L)
    print(f"\n{variant} {mode}: deviation from the dilated unit snake {dev}")
    assert max(dev.values()) < 1e-8, dev
    assert np.abs(a.z).max() > 0.5  # the turns and jumps of the table are in the comparison


def test_the_reference_shape_of_the_L_snake_is_the_dilated_one():
    """eta_r of (36) for an L-snake is that of the unit snake on the dilated reference: rho in
    units of 1 / L (the scenario builds it for the link length the controller believes)."""
    L = L_SHORT
    t = np.linspace(0.0, 60.0, 6001)
    short = snake_world(PAPER_TABLE, L, "zoh", 1.0, 60.0, 100.0).reference().sample(t)
    unit = snake_world(PAPER_TABLE, 1.0, "zoh", 1.0 / L, 60.0, 100.0).reference().sample(t)
    np.testing.assert_allclose(short.eta_r, unit.eta_r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(short.eta_r_dot, unit.eta_r_dot, rtol=0, atol=1e-12)
    assert np.ptp(short.eta_r[:, 0]) > 0.5  # the turning rows are in the comparison
    # and the controller's belief, not the plant, sets it
    wrong = snake_world(
        PAPER_TABLE, L, "zoh", 1.0, 60.0, 100.0, perturbations={"model_mismatch": {"link_length": 1.0}}
    )
    unscaled = wrong.reference().sample(t)
    assert not np.allclose(unscaled.eta_r, short.eta_r)


# ---- the kinematics of an L-snake

LENGTHS = [0.3, 0.7, 2.5]


def _phis(rng):
    return random_shapes(rng, 40, 0.15)


def _axle_lateral_velocity(g, phi, g_dot, phi_dot, gamma, length, h, central=True):
    """Lateral velocity (m/s) of the mid, head and tail axles when g and phi move at g_dot and
    phi_dot: by a central difference of step h, or the forward step ``(q(h) - q(0)) / h``."""
    here = segment_poses(g, phi, gamma, link_length=length)
    plus = segment_poses(g + h * g_dot, phi + h * phi_dot, gamma, link_length=length)
    minus = segment_poses(g - h * g_dot, phi - h * phi_dot, gamma, link_length=length) if central else here
    out = []
    for axle, heading in (
        ("p_c", here.heading_mid),
        ("head_axle", here.heading_head),
        ("tail_axle", here.heading_tail),
    ):
        vel = (getattr(plus, axle) - getattr(minus, axle)) / ((2.0 if central else 1.0) * h)
        out.append(float(vel @ np.array([-math.sin(heading), math.cos(heading)])))
    return np.array(out)


@pytest.mark.parametrize("length", LENGTHS)
def test_phi_rate_keeps_every_axle_of_an_L_snake_rolling(length, rng):
    gamma = math.pi / 3
    for p in _phis(rng):
        g = np.array([*rng.uniform(-5, 5, size=2), rng.uniform(-math.pi, math.pi)])
        v = rng.uniform(-2.0, 2.0, size=2)
        g_dot = g_rate(g, v, gamma)  # = X(g) C v
        pd = phi_rate(p, v, length)
        scale = 1.0 + np.abs(v).max() + length * np.abs(pd).max()
        central = _axle_lateral_velocity(g, p, g_dot, pd, gamma, length, 1e-6)
        assert np.abs(central).max() < 1e-7 * scale, (central, p, v)
        # one step of dt: the lateral velocity is O(dt), first order in dt
        s1 = np.abs(_axle_lateral_velocity(g, p, g_dot, pd, gamma, length, 1e-3, central=False)).max()
        s2 = np.abs(_axle_lateral_velocity(g, p, g_dot, pd, gamma, length, 1e-4, central=False)).max()
        assert s2 <= 0.15 * s1 + 1e-9 * scale, (s1, s2)
        assert s1 <= 1e-3 * scale**2, (s1, p, v)  # dt times the square of the speeds
        # the joint rates of the paper's snake (L = 1) make the head or tail axle of this one slip
        if abs(v[0]) > 0.3 and abs(length - 1.0) > 0.2:
            wrong = _axle_lateral_velocity(g, p, g_dot, phi_rate(p, v), gamma, length, 1e-6)
            assert np.abs(wrong[1:]).max() > 1e-3, (wrong, p, v)


@pytest.mark.parametrize("length", LENGTHS)
def test_body_velocity_inverts_phi_rate_for_any_link_length(length, rng):
    for p in _phis(rng):
        v = rng.uniform(-2.0, 2.0, size=2)
        pd = phi_rate(p, v, length)
        np.testing.assert_allclose(pd, A_phi(p) @ np.array([v[0] / length, v[1]]), rtol=1e-15, atol=1e-15)
        scale = (1.0 + length) / abs(det_A_phi(p))
        np.testing.assert_allclose(body_velocity(p, pd, length), v, rtol=0, atol=1e-13 * scale)
        w = rng.uniform(-3.0, 3.0, size=2)
        np.testing.assert_allclose(
            phi_rate(p, body_velocity(p, w, length), length), w, rtol=0, atol=1e-13 * scale
        )
        # the L-snake's v_l is L times the paper snake's for the same joint rates
        np.testing.assert_allclose(
            body_velocity(p, w, length)[0], length * body_velocity(p, w)[0], rtol=1e-14
        )


# --------------------------------------------------------------------------- 6. a 0.7 m snake


def test_a_short_snake_converges_at_k_g_where_eta_r_is_constant():
    """Windows 3 (straight line) and 4 (turn in place) of the paper's run, bounds of its expect.

    In the paper's continuous-time loop (the mode of that expect). Under a zero-order hold the
    fit over these windows measures the O(dt) floor of ||z|| that the exponential reaches in them
    (about 5e-3 at 1 kHz, 1.4e-3 at 4 kHz), for L = 1 as well: the paper's own run gives 0.46
    and 0.03 in zoh at 1 kHz."""
    scen = load_scenario(
        PAPER, {"plant.link_length": L_SHORT, "duration": 37.0, "outputs.figures": False, "expect": []}
    )
    assert scen.spec.control_mode == "continuous" and scen.controller_spec().link_length == L_SHORT
    r, _, m = run(scen)
    assert r.completed
    w3, w4 = m["windows"][3], m["windows"][4]
    assert (w3["t0"], w4["t0"]) == (21.0, 28.0)
    print(f"\nL = {L_SHORT} continuous: decay rates w3 {w3['z_decay_rate']:.4f}, w4 {w4['z_decay_rate']:.4f}")
    assert 0.95 <= w3["z_decay_rate"] <= 1.05
    assert 0.98 <= w4["z_decay_rate"] <= 1.02
    assert m["phi_gap_min_rad"] >= 0.2 and m["phi_abs_max_rad"] < math.pi - 0.2


def test_a_short_snake_on_the_paper_reference_and_a_controller_that_believes_1_m():
    """The whole paper run under a 1 kHz hold, L = 0.7: no singular shape; the controller that
    believes the paper's 1 m snake tracks measurably worse."""
    agree = paper({"plant.link_length": L_SHORT, "expect": []}, duration=60.0)
    wrong = paper(
        {
            "plant.link_length": L_SHORT,
            "expect": [],
            "perturbations": {"model_mismatch": {"link_length": 1.0}},
        },
        duration=60.0,
    )
    assert agree.believed_geometry()[0] == L_SHORT and wrong.believed_geometry()[0] == 1.0
    assert wrong.controller_spec().link_length == 1.0
    a, _, ma = run(agree)
    b, _, mb = run(wrong)
    assert a.completed and b.completed
    for m in (ma, mb):
        assert m["phi_gap_min_rad"] >= 0.2 and m["phi_abs_max_rad"] < math.pi - 0.2
    # before the reversing turns (t < 45: windows 0-5), the z of the true state and the position
    # error; the whole run's z_norm_max is set after t = 45 by a transient whose size varies
    # erratically with the control rate (2.3 to 3.3 for L = 0.7), so it is printed, not compared
    za = max(w["z_norm_max"] for w in ma["windows"][:6])
    zb = max(w["z_norm_max"] for w in mb["windows"][:6])
    print(
        f"\nL = {L_SHORT} zoh 1 kHz: agreeing z_norm_max {ma['z_norm_max']:.4f} (t < 45: {za:.4f}), "
        f"position_error_max {ma['position_error_max_m']:.4f}, phi_gap_min {ma['phi_gap_min_rad']:.4f}, "
        f"|phi| max {ma['phi_abs_max_rad']:.4f}, decay w3 {ma['windows'][3]['z_decay_rate']:.4f} "
        f"w4 {ma['windows'][4]['z_decay_rate']:.4f}\n"
        f"  believing 1 m: z_norm_max {mb['z_norm_max']:.4f} (t < 45: {zb:.4f}), "
        f"position_error_max {mb['position_error_max_m']:.4f}, phi_gap_min {mb['phi_gap_min_rad']:.4f}"
    )
    assert zb > 1.5 * za
    assert mb["position_error_max_m"] > 1.3 * ma["position_error_max_m"]


# --------------------------------------------------------------------------- continuous time


def continuous(overrides: dict | None = None, duration: float = 20.0):
    """paper_section5 in its own continuous mode (RK4 at 2 kHz), shortened."""
    ov = {"duration": duration, "outputs.figures": False, "expect": []}
    ov.update(overrides or {})
    scen = load_scenario(PAPER, ov)
    assert scen.spec.control_mode == "continuous"
    return scen


def test_an_identity_channel_on_the_continuous_loop_integrates_the_same_ode():
    """The perturbed continuous loop (the plant's kinematics (9)-(10) under the law's command,
    the law on what the channel passes) with every stage the identity is the controller's own
    closed-loop ODE: the same run to the arithmetic's rounding, not bit for bit (the plant's
    rate is computed by the plant's function, not the law's)."""
    scen = continuous()
    plain = run_with(scen)[0]
    with_channel = run_with(scen, channel=Channel(PerturbationSpec(), scen.dt, 0))[0]
    assert plain.completed and with_channel.completed
    pairs = {
        "g": (plain.g, with_channel.g),
        "phi": (plain.phi, with_channel.phi),
        "alpha": (plain.signal("alpha"), with_channel.signal("alpha")),
        "z": (plain.z, with_channel.z),
    }
    for name, (a, b) in pairs.items():
        err = np.max(np.abs(a - b)) / np.max(np.abs(a))
        print(f"\n{name}: max |difference| / max |value| = {err:.2e}")
        assert err < 1e-11, name
    assert np.array_equal(with_channel.applied, with_channel.command)


def test_a_rate_limit_on_the_continuous_loop_holds_at_every_stage():
    """Saturation of the joint rates in continuous time: the applied rate never exceeds the limit,
    the command does, and the tracking degrades as under the 1 kHz hold with the same limit."""
    limit = 10.0
    scen = continuous({"perturbations": {"actuator": {"rate_limit_rad_s": limit}}}, duration=44.0)
    res, _, m = run(scen)
    assert res.completed
    assert np.nanmax(np.abs(res.applied)) <= limit and np.nanmax(np.abs(res.phi_dot)) <= limit
    assert np.nanmax(np.abs(res.command)) > limit
    zoh = paper({"duration": 44.0, "expect": [], "perturbations": {"actuator": {"rate_limit_rad_s": limit}}})
    _, _, mz = run(zoh)
    free = run(continuous(duration=44.0))[2]
    print(
        f"\nrate limit {limit} rad/s, t < 44 s: max ||z|| continuous {m['z_norm_max']:.4f}, "
        f"zoh 1 kHz {mz['z_norm_max']:.4f}, unlimited {free['z_norm_max']:.4f}"
    )
    assert m["z_norm_max"] > 2.0 * free["z_norm_max"]
    assert abs(m["z_norm_max"] - mz["z_norm_max"]) < 0.1 * mz["z_norm_max"]


def test_sensor_noise_on_the_continuous_loop_is_drawn_at_the_instants_and_held_over_each_step(monkeypatch):
    """Noise sampled at the control instants: each RK4 step's four stages read the draws of its
    instant (a counting stage sees each instant four times, the last one once, and the same draw
    every time); the run is deterministic in the seed and moves with it."""
    import numba

    from snakectl.control.loop import STAGE
    from snakectl.sim.channel import Stage
    from snakectl.sim.continuous import run_continuous
    from snakectl.sim.zoh import initial_observation

    @numba.njit(STAGE)
    def count(k, params, state, draws, x):
        state[2 * k] += 1.0
        if state[2 * k] == 1.0:
            state[2 * k + 1] = draws[0]
        elif state[2 * k + 1] != draws[0]:
            state[2 * k + 1] = np.nan

    import snakectl.sim.record

    monkeypatch.setattr(snakectl.sim.record, "CHUNK", 1000)  # 4001 steps over five chunks
    scen = continuous(duration=2.0)
    stage = Stage("sensing", count, np.empty(0), np.zeros(2 * scen.n_steps), 50.0, draws=1, stream="count")
    channel = Channel(PerturbationSpec(), scen.dt, 0, stages=[stage])
    plant, controller, reference = build_plant(scen), scen.build_controller(), scen.reference()
    obs, _ = initial_observation(plant, reference, channel)
    controller.reset(obs)
    # straight to the integrator: simulate refuses a stage with a state on a continuous loop
    # (a state that moves once per period); this one only counts its calls
    res = run_continuous(
        reference,
        controller.continuous(),
        controller.signals,
        obs.g,
        obs.phi,
        scen.dt,
        scen.n_steps,
        channel=channel,
        plant_geometry=(plant.gamma, plant.link_length),
    )
    assert res.completed
    calls = channel.sensing.states[0].reshape(-1, 2)
    # instant 0 is read by the controller's reset too (Channel.start works on a copy)
    assert np.all(calls[:-1, 0] == 4.0) and calls[-1, 0] == 1.0
    assert np.all(np.isfinite(calls[:, 1])), "a step's stages read different draws"

    noisy = {"perturbations": {"sensor_noise": {"std": {"x": 0.02, "theta": 0.02, "phi": 0.01}}}}
    a = run(continuous({**noisy, "seed": 3}))[0]
    b = run(continuous({**noisy, "seed": 3}))[0]
    c = run(continuous({**noisy, "seed": 4}))[0]
    assert np.array_equal(a.z, b.z) and np.array_equal(
        a.perturbed["measured"], b.perturbed["measured"], equal_nan=True
    )
    assert not np.array_equal(a.z, c.z)
    seen = a.perturbed["measured"][:, 0] - a.g[:, 0]
    assert 0.018 < np.std(seen) < 0.022  # 40001 draws of 0.02 m
    assert not np.array_equal(a.z, a.z_measured)  # the metrics are the true snake's


def test_a_continuous_run_with_biased_sensors_starts_the_snake_where_it_is():
    """The sensors' bias and instant 0's noise are in what the controller reads, not in the
    plant: the integrated snake starts at the scenario's initial pose, and the measurement of
    every sample is the true state plus the bias (with no noise: exactly that sum)."""
    bias = {"x": 0.05, "theta": 0.01}
    res = run(continuous({"perturbations": {"sensor_noise": {"bias": bias}}}, duration=2.0))[0]
    plain = run(continuous(duration=2.0))[0]
    assert np.array_equal(res.g[0], plain.g[0]) and np.array_equal(res.phi[0], plain.phi[0])
    seen = res.perturbed["measured"]
    assert np.array_equal(seen[:, 0], res.g[:, 0] + 0.05)
    assert np.array_equal(seen[:, 2], res.g[:, 2] + 0.01)
    assert np.array_equal(seen[:, 1], res.g[:, 1]) and np.array_equal(seen[:, 3:5], res.phi)
    assert not np.array_equal(res.g, plain.g)  # the controller acted on what it read


def test_a_gamma_only_mismatch_on_the_continuous_loop_integrates_the_plant_apart():
    """A law that believes another gamma* than the plant's: the loop integrates the plant's own
    kinematics (not the law's model), which a run of the law with the plant's gamma does not."""
    gamma = load_scenario(PAPER).spec.controller.gamma
    wrong = run(continuous({"perturbations": {"model_mismatch": {"gamma": gamma + 0.1}}}, duration=10.0))
    same = run(continuous(duration=10.0))
    assert wrong[0].completed and wrong[0].perturbed is None  # no channel: nothing else recorded
    print(
        f"\ngamma* + 0.1 believed, t < 10 s: max ||z|| {wrong[2]['z_norm_max']:.4f} "
        f"(agreeing {same[2]['z_norm_max']:.4f})"
    )
    assert wrong[2]["z_norm_max"] > 1.2 * same[2]["z_norm_max"]


def test_a_continuous_mismatch_is_refused_for_a_form_that_states_no_geometry(monkeypatch, tmp_path):
    """Without ContinuousForm.geometry the loop cannot tell the law's model from the plant, so a
    mismatch would silently integrate the believed snake: validate refuses it."""
    import dataclasses

    from snakectl.control.tf.controller import TFController
    from snakectl.io.errors import ScenarioError

    original = TFController.continuous
    monkeypatch.setattr(
        TFController, "continuous", lambda self: dataclasses.replace(original(self), geometry=None)
    )
    with pytest.raises(ScenarioError, match="model_mismatch"):
        continuous({"perturbations": {"model_mismatch": {"link_length": 0.8}}})


def test_a_model_mismatch_on_the_continuous_loop_is_the_short_snake_under_a_1_m_law():
    """The 0.7 m snake under the law that believes 1 m, in continuous time: the run differs from
    the agreeing one, as under the 1 kHz hold, by about as much."""
    short = {"plant.link_length": L_SHORT}
    agree = run(continuous(short, duration=44.0))[2]
    wrong = run(
        continuous({**short, "perturbations": {"model_mismatch": {"link_length": 1.0}}}, duration=44.0)
    )[2]
    wrong_zoh = run(
        paper(
            {
                **short,
                "duration": 44.0,
                "expect": [],
                "perturbations": {"model_mismatch": {"link_length": 1.0}},
            }
        )
    )[2]
    print(
        f"\nL = {L_SHORT}, t < 44 s: max ||z|| agreeing {agree['z_norm_max']:.4f}, believing 1 m "
        f"{wrong['z_norm_max']:.4f} (zoh 1 kHz {wrong_zoh['z_norm_max']:.4f})"
    )
    assert wrong["z_norm_max"] > 1.5 * agree["z_norm_max"]
    assert abs(wrong["z_norm_max"] - wrong_zoh["z_norm_max"]) < 0.1 * wrong_zoh["z_norm_max"]


# --------------------------------------------------------------------------- 7. bad input


REFUSED = [
    pytest.param(
        PAPER,
        {"perturbations": {"delay": {"measurement_s": 0.0005}}},
        "perturbations.delay.measurement_s",
        ("continuous", "FIFO", "control_mode: zoh"),
        id="a_delay_on_a_continuous_run",
    ),
    pytest.param(
        PAPER,
        {"perturbations": {"actuator": {"rate_limit_rad_s": 20.0, "slew_limit_rad_s2": 500.0}}},
        "perturbations.actuator.slew_limit_rad_s2",
        ("continuous", "control_mode: zoh"),
        id="a_slew_limit_on_a_continuous_run",
    ),
    pytest.param(
        PAPER,
        {"control_mode": "zoh", "perturbations": {"wheel_friction": [0.5, 1.0]}},
        "perturbations.wheel_friction",
        ("kinematic",),
        id="wheel_friction_on_the_kinematic_plant",
    ),
    pytest.param(
        PAPER,
        {"control_mode": "zoh", "perturbations": {"pushes": [{"t_s": 1.0, "force_n": 10.0}]}},
        "perturbations.pushes",
        ("kinematic",),
        id="pushes_on_the_kinematic_plant",
    ),
    pytest.param(
        PAPER,
        {"control_mode": "zoh", "perturbations": {"actuator": {"torque_limit_nm": 5.0}}},
        "perturbations.actuator.torque_limit_nm",
        ("kinematic",),
        id="torque_limit_on_the_kinematic_plant",
    ),
    pytest.param(
        UNDULATION,
        {
            "plant": {"type": "kinematic"},
            "expect": [],
            "perturbations": {"model_mismatch": {"link_length": 0.9}},
        },
        "perturbations.model_mismatch",
        ("undulation",),
        id="model_mismatch_on_the_open_loop_gait",
    ),
    pytest.param(
        PAPER,
        {"control_mode": "zoh", "duration": 1.0, "perturbations": {"delay": {"actuation_s": 1.0}}},
        "perturbations.delay.actuation_s",
        ("shorter than the run",),
        id="a_delay_as_long_as_the_run",
    ),
    pytest.param(
        PAPER,
        {"control_mode": "zoh", "perturbations": {"sensor_noise": {"bias": {"phi": [0.0, 4.18879]}}}},
        "perturbations.sensor_noise.bias.phi",
        ("singular",),
        id="a_bias_that_makes_the_measured_shape_singular",
    ),
]


@pytest.mark.parametrize(("source", "changes", "key", "expect"), REFUSED)
def test_validate_refuses_perturbations_the_run_cannot_apply(source, changes, key, expect, tmp_path):
    path = write_scenario(tmp_path, source, changes)
    assert_refused(run_cli("validate", str(path)), str(path), key, *expect)


# --------------------------------------------------------------------------- push recovery


def _push_metrics(pushes, t, zn):
    om = OnlineMetrics([(0.0, float(t[-1]) + 1.0)], pushes=pushes)
    n = t.size
    run = SimpleNamespace(
        t=t,
        z_norm=zn,
        z=np.column_stack([zn, np.zeros((n, 4))]),
        g=np.zeros((n, 3)),
        phi=np.tile([2.0, -2.0], (n, 1)),
        phi_dot=np.zeros((n, 2)),
        command=np.zeros((n, 2)),
        applied=np.zeros((n, 2)),
        perturbed=None,
        ref=SimpleNamespace(g_r=np.zeros((n, 3))),
    )
    om.add(run)
    return om.result()


def test_push_recovery_is_measured_against_the_value_before_the_push():
    """||z|| = 0.1 before a push over [1, 1.5), up to 1 during it, then decaying: recovery is the
    first instant from the push's end at or below 0.1; a push at t = 0 has a peak but nothing to
    recover to; two pushes starting together are each watched until the next later one."""
    t = np.arange(0.0, 10.0, 0.01)
    zn = np.where(t < 1.0, 0.1, np.where(t < 1.5, 1.0, np.exp(-(t - 1.5))))
    m = _push_metrics([(1.0, 1.5)], t, zn)
    (p,) = m["pushes"]
    assert p["z_before"] == 0.1 and p["z_peak"] == 1.0
    want = t[(t >= 1.5) & (zn <= 0.1)][0] - 1.5  # ln 10 = 2.30 s
    assert p["recovery_s"] == pytest.approx(want) and abs(want - math.log(10.0)) < 0.011
    assert m["push_recovery_s_max"] == p["recovery_s"] and m["push_z_peak_max"] == 1.0
    # not recovered before the next push: None, and the maximum says so
    m = _push_metrics([(1.0, 1.5), (2.0, 2.5)], t, zn)
    assert m["pushes"][0]["recovery_s"] is None and m["push_recovery_s_max"] is None
    # at t = 0: its peak, no recovery
    m = _push_metrics([(0.0, 0.5)], t, zn)
    assert m["pushes"][0]["z_before"] is None and m["pushes"][0]["z_peak"] == 1.0
    assert m["pushes"][0]["recovery_s"] is None and m["push_z_peak_max"] == 1.0
    # two pushes at once: the same window for both, in the scenario's order
    m = _push_metrics([(1.0, 1.5), (1.0, 1.2)], t, zn)
    assert [p["t_end_s"] for p in m["pushes"]] == [1.5, 1.2]
    assert all(p["z_peak"] == 1.0 and p["recovery_s"] is not None for p in m["pushes"])
