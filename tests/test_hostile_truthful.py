"""The summary says what happened: friction use against the cone whatever mu is, the sample a
stop was detected on among the metrics, controller time named for what was timed, control steps
counted as steps (not as recorded samples)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hostile_cli import PAPER, PAPER_MUJOCO, assert_consistent, assert_exit, cli, scenario


def _skidding(tmp, mu: float):
    """A turn in place on the MuJoCo plant at the paper's speed: the wheels skid."""
    data = yaml.safe_load(PAPER_MUJOCO.read_text(encoding="utf-8"))
    data.update(name=f"skid_{mu}", duration=1.0)
    data["plant"]["friction"] = mu
    data.pop("perturbations", None)  # every wheel at mu (the shipped scenario draws them near 1)
    data.pop("replicates", None)
    data.pop("expect", None)
    data["reference"]["table"] = [{"t0": 0.0, "t1": 1.0, "v": [0.0, 0.0, 0.6]}]
    data["outputs"]["figures"] = False
    path = tmp / f"skid_{mu}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("mu", [0.05, 0.3])
def test_friction_use_is_one_on_the_cone_whatever_mu_is(tmp_path, mu):
    """|F_t| / (mu F_n): contacts that saturate read 1 (not mu), and never more than 1 beyond the
    solver's rounding."""
    proc = cli(tmp_path, "run", str(_skidding(tmp_path, mu)), "--out", "o")
    assert proc.returncode in (0, 1), proc.stderr
    s = assert_consistent(tmp_path / "o")
    slip = s["metrics"]["slip"]
    assert slip["friction_use_max"] == pytest.approx(1.0, abs=1e-6), slip["friction_use_max"]
    ts = np.load(tmp_path / "o" / "timeseries.npz")
    use = ts["slip_friction_use"]
    assert np.nanmax(use) <= 1.0 + 1e-6 and np.nanmin(use) >= 0.0


def test_the_sample_a_stop_was_detected_on_is_in_the_metrics(tmp_path):
    """A stop margin wider than the run's closest approach: the stopping shape is the last sample
    recorded and the metrics' shape extremes include it."""
    path = scenario(tmp_path, duration=20.0, stop={"singular_margin": 0.6})
    data = yaml.safe_load(path.read_text())
    data["reference"]["table"] = yaml.safe_load(PAPER.read_text())["reference"]["table"][:3]
    path.write_text(yaml.safe_dump(data))
    proc = cli(tmp_path, "run", str(path), "--out", "o")
    assert_exit(proc, 1)
    s = assert_consistent(tmp_path / "o")
    assert s["stop_reason"] == "near_singular_shape"
    ts = np.load(tmp_path / "o" / "timeseries.npz")
    assert ts["t"][-1] == s["duration_s"]
    phi = ts["phi"][-1]
    gap = abs(phi[0] - phi[1])
    assert gap < 0.6 or np.abs(phi).max() > np.pi - 0.6
    assert s["metrics"]["phi_gap_min_rad"] <= gap
    assert s["metrics"]["phi_abs_max_rad"] >= np.abs(phi).max()


@pytest.mark.parametrize(
    ("source", "mode", "timing"),
    [
        (PAPER, "zoh", "compiled_loop"),  # the kinematic plant has a compiled loop too
        (PAPER, "continuous", "continuous"),
        (PAPER_MUJOCO, "zoh", "compiled_loop"),
    ],
)
def test_controller_time_is_named_for_what_was_timed(tmp_path, source, mode, timing):
    """Only the Python hold loop times the controller alone; a compiled loop (controller and
    physics in one kernel) and the RK4 kernel report their time per control step instead."""
    path = scenario(tmp_path, duration=0.5, source=source, control_mode=mode, control_rate_hz=200.0)
    proc = cli(tmp_path, "run", str(path), "--out", "o")
    assert_exit(proc, 0)
    t = assert_consistent(tmp_path / "o")["timing"]
    assert t["controller_timing"] == timing
    assert t["loop_us_per_control_step"] > 0
    if timing == "per_evaluation":
        assert 0 < t["controller_us_median"] <= t["controller_us_p99"]
    else:
        assert t["controller_us_median"] is None and t["controller_us_p99"] is None


def test_steps_count_control_steps_not_recorded_samples(tmp_path):
    """2 s at 1 kHz recorded at 10 Hz: 2001 control steps, 21 recorded samples."""
    path = scenario(
        tmp_path,
        duration=2.0,
        control_mode="zoh",
        control_rate_hz=1000.0,
        outputs={"record_rate_hz": 10.0, "figures": False},
    )
    proc = cli(tmp_path, "run", str(path), "--out", "o")
    assert_exit(proc, 0)
    s = assert_consistent(tmp_path / "o")
    assert s["timing"]["steps"] == 2001
    assert np.load(tmp_path / "o" / "timeseries.npz")["t"].size == 21
