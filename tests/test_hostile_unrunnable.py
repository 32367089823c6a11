"""Accepted but unrunnable: settings each within its own range that together cannot run (a
control period longer than the run, a record rate the run cannot meet, MuJoCo sub-steps that
would stall, a model MuJoCo does not compile). ``validate`` refuses them with exit 2 naming
the key; ``run`` refuses them before it writes anything. Positive controls at the limits run to
an honest end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from snakectl.plants.mujoco.spec import MAX_PHYSICS_STEPS, MAX_SUBSTEPS

from hostile import assert_honest_end, assert_refused, base, cli, mujoco_base, set_key, write


def _long(data: dict, duration: float) -> dict:
    """Stretch the run (and its last table row) to duration s."""
    data["duration"] = duration
    data["reference"]["table"][-1]["t1"] = duration
    return data


CASES = [
    # (id, scenario, key, words of the problem)
    (
        "period_longer_than_run",
        set_key(base(), "control_rate_hz", 1.0),
        "control_rate_hz",
        "longer than the run",
    ),
    (
        "record_rate_above_control_rate",
        set_key(base(), "outputs.record_rate_hz", 5000.0),
        "outputs.record_rate_hz",
        "above control_rate_hz",
    ),
    (
        "record_period_longer_than_run",
        set_key(base(), "outputs.record_rate_hz", 1.0),
        "outputs.record_rate_hz",
        "longer than the run",
    ),
    (
        "mujoco_substeps_per_control_step",
        set_key(mujoco_base(), "plant.timestep", 1e-8),
        "plant.timestep",
        f"{MAX_SUBSTEPS:.0e}",
    ),
    (
        "mujoco_total_physics_steps",
        set_key(_long(mujoco_base(), 1000.0), "plant.timestep", 1e-5),
        "plant.timestep",
        f"{MAX_PHYSICS_STEPS:.0e}",
    ),
    (
        "mujoco_slip_rate_above_physics_rate",
        set_key(mujoco_base(), "plant.slip_rate_hz", 5000.0),
        "plant.slip_rate_hz",
        "physics rate",
    ),
    (
        "mujoco_slip_log_memory",
        set_key(_long(mujoco_base(), 40000.0), "plant.slip_rate_hz", None),
        "plant.slip_rate_hz",
        "GiB",
    ),
    (
        "mujoco_wheel_too_light_to_compile",
        set_key(set_key(mujoco_base(), "plant.wheel_mass", 1e-9), "plant.wheel_radius", 1e-5),
        "plant.wheel_mass",
        "does not compile",
    ),
    (
        # compiles, but a 5 ms step on 1 cm links makes MuJoCo blow up at rest: the plant's fault
        "mujoco_does_not_settle",
        set_key(
            set_key(set_key(mujoco_base(), "plant.timestep", 0.005), "plant.link_length", 0.01),
            "control_rate_hz",
            200.0,
        ),
        "plant",
        "does not settle",
    ),
    (
        "mujoco_link_too_short_to_compile",
        set_key(mujoco_base(), "plant.link_length", 1e-9),
        "plant.link_length",
        "does not compile",
    ),
]


@pytest.mark.parametrize(("data", "key", "words"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_validate_refuses(data: dict, key: str, words: str, tmp_path: Path):
    scen = write(tmp_path, data)
    proc = cli(tmp_path, "validate", str(scen))
    assert_refused(proc, None, str(scen), f"key '{key}'", words)
    assert "key 'initial" not in proc.stderr, proc.stderr


@pytest.mark.parametrize(
    "case_id", ["period_longer_than_run", "mujoco_wheel_too_light_to_compile", "mujoco_does_not_settle"]
)
def test_run_refuses_before_writing(case_id: str, tmp_path: Path):
    _, data, key, words = next(c for c in CASES if c[0] == case_id)
    scen = write(tmp_path, data)
    out = tmp_path / "out"
    proc = cli(tmp_path, "run", str(scen), "--out", str(out))
    assert_refused(proc, out, str(scen), f"key '{key}'", words)


def test_long_settling_failure_is_the_plants_and_writes_nothing(tmp_path: Path):
    """A settling too long for validation to repeat (25000 steps) that fails at run time is
    still bad input blamed on the plant, before any run folder exists."""
    data = mujoco_base()
    data.update(control_rate_hz=250.0)
    data["plant"].update(timestep=0.004, link_length=0.01, settle_s=100.0)
    scen = write(tmp_path, data)
    assert cli(tmp_path, "validate", str(scen)).returncode == 0
    out = tmp_path / "out"
    proc = cli(tmp_path, "run", str(scen), "--out", str(out))
    assert_refused(proc, out, str(scen), "key 'plant'", "before t = 0")
    assert "key 'initial" not in proc.stderr


def test_record_rate_at_the_control_rate_runs(tmp_path: Path):
    """Positive control: recording at the control rate itself records every control instant."""
    data = set_key(base(), "outputs.record_rate_hz", 2000.0)
    out = tmp_path / "out"
    proc = cli(tmp_path, "run", str(write(tmp_path, data)), "--out", str(out))
    summary = assert_honest_end(proc, out)
    t = np.load(out / "timeseries.npz")["t"]
    assert t.size == summary["timing"]["steps"] == 1001
    assert np.allclose(np.diff(t), 1.0 / 2000.0)


def test_record_period_equal_to_the_run_validates(tmp_path: Path):
    """Positive control: the slowest record rate allowed, one sample each end of the run."""
    proc = cli(tmp_path, "validate", str(write(tmp_path, set_key(base(), "outputs.record_rate_hz", 2.0))))
    assert proc.returncode == 0, proc.stderr


def test_mujoco_at_the_friction_limit_runs(tmp_path: Path):
    """Positive control: the largest friction allowed compiles, settles and runs to an honest end,
    and a plant failure is never blamed on ``initial``."""
    data = set_key(set_key(mujoco_base(), "plant.friction", 100.0), "duration", 0.2)
    data["reference"]["table"] = [{"t0": 0.0, "t1": 0.2, "v": [0.2, 0.0, 0.0]}]
    out = tmp_path / "out"
    proc = cli(tmp_path, "run", str(write(tmp_path, data)), "--out", str(out))
    summary = assert_honest_end(proc, out)
    assert summary["plant"] == "mujoco"
    if summary["completed"]:
        assert summary["metrics"]["slip"]["samples"] > 0
