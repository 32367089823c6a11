"""Numbers that blow up during a run: a controller that returns NaN or an overflowing command,
a state that leaves the floats. The run ends honestly (exit 1, ``completed: false``, reason
``non_finite`` or the plant's own), its summary is strict JSON (null, never NaN or Infinity) and
its folder holds exactly what the summary lists."""

from __future__ import annotations

import json
import textwrap

import pytest
import yaml
from hostile_cli import assert_consistent, assert_exit, cli_subprocess

#: Each case loads its --plugin into the registry: a process of its own (whole runs: seconds).
pytestmark = pytest.mark.full

PLUGIN = textwrap.dedent(
    '''
    """A controller that misbehaves from t_bad on: returns NaN, inf, or a huge finite rate."""
    from typing import Literal

    import numpy as np

    import snakectl


    class BadSpec(snakectl.Spec):
        """A misbehaving controller, for tests."""

        type: Literal["bad"] = "bad"
        """``bad``."""
        gamma: float = 1.0471975511965976
        """gamma*, rad."""
        value: str = "nan"
        """What it returns from t_bad on: nan, inf or huge."""
        t_bad: float = 0.2
        """s."""


    class Bad(snakectl.ControllerBase):
        name = "bad"
        signals = snakectl.Signals.of_controller([("level", 1, "-")])

        def __init__(self, spec):
            self.spec = spec
            self.out = np.zeros(self.signals.size)

        def command(self, obs, dt):
            bad = {"nan": np.nan, "inf": np.inf, "huge": 1e300}[self.spec.value]
            v = bad if obs.t >= self.spec.t_bad else 0.1
            self.out[0:2] = v
            self.out[2] = v
            return self.out


    snakectl.register("controller", "bad", BadSpec, Bad, summary="misbehaves, for tests")
    '''
)


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"{token} in a summary")

    return json.loads(text, parse_constant=refuse)


def _scenario(tmp, value, plant="kinematic"):
    data = {
        "name": f"bad_{value}_{plant}",
        "duration": 1.0,
        "control_rate_hz": 100.0,
        "plant": {"type": plant},
        "controller": {"type": "bad", "value": value},
        "reference": {"table": [{"t0": 0.0, "t1": 1.0, "v": [0.0, 0.0, 0.0]}]},
        "outputs": {"figures": True},
    }
    path = tmp / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data))
    (tmp / "bad_plugin.py").write_text(PLUGIN)
    return path


@pytest.mark.parametrize(
    ("value", "plant"), [("nan", "kinematic"), ("inf", "kinematic"), ("huge", "kinematic"), ("nan", "mujoco")]
)
def test_a_command_that_blows_up_ends_the_run_honestly(tmp_path, value, plant):
    path = _scenario(tmp_path, value, plant)
    proc = cli_subprocess(tmp_path, "run", str(path), "--plugin", "bad_plugin.py", "--out", "o")
    assert_exit(proc, 1)
    s = assert_consistent(tmp_path / "o")
    assert s is not None and s["completed"] is False
    text = (tmp_path / "o" / "summary.json").read_text()
    _strict(text)  # no NaN, Infinity
    # the stop is at t_bad (NaN/inf are refused as commands) or where the state gave way
    if value in ("nan", "inf"):
        assert s["stop_reason"] == "non_finite", s["stop_message"]
        assert s["duration_s"] == pytest.approx(0.2)
    else:
        assert s["stop_reason"] in ("non_finite", "near_singular_shape", "singular_shape", "physics_unstable")
    assert s["metrics"]["position_error_max_m"] is None or s["metrics"]["position_error_max_m"] >= 0
    assert "stopped" in proc.stdout.lower() or "STOPPED" in proc.stdout


def test_the_summary_of_a_blown_up_run_says_null_where_a_number_is_undefined(tmp_path):
    """Every sample after t_bad is NaN: the command maximum over the finite ones is a number, and
    nothing in the summary is a NaN token."""
    path = _scenario(tmp_path, "nan")
    proc = cli_subprocess(tmp_path, "run", str(path), "--plugin", "bad_plugin.py", "--out", "o")
    assert_exit(proc, 1)
    s = _strict((tmp_path / "o" / "summary.json").read_text())
    assert s["metrics"]["phi_dot_abs_max_rad_s"] == pytest.approx(0.1)
    assert s["metrics"]["z_norm_max"] is None  # this controller has no z
