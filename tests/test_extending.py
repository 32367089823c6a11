"""Extending through the public API only: a controller defined here runs on both plants through
``snakectl run``; the walk-through in docs/extending.md runs as written."""

import json
import math
import re
import subprocess
import sys
from typing import Literal

import numpy as np
import pytest
import yaml

import snakectl
from snakectl.cli import main as snakectl_main

from conftest import ROOT

TARGET = [2.3, -1.9]


class HoldSpec(snakectl.Spec):
    """A proportional shape hold, defined by a user."""

    type: Literal["test_hold"] = "test_hold"
    """``test_hold``: a proportional joint-angle hold."""
    gamma: float = math.pi / 3
    """gamma*, rad."""
    k: float = 2.0
    """Gain, 1/s."""
    target: list[float] = TARGET
    """The shape to hold, rad."""


class Hold(snakectl.ControllerBase):
    name = "test_hold"
    signals = snakectl.Signals.of_controller([("phi_error", 2, "rad")])

    def __init__(self, spec):
        self.k, self.target = spec.k, np.asarray(spec.target, float)
        self.out = np.zeros(self.signals.size)

    def command(self, obs, dt):
        e = self.target - obs.phi
        self.out[0:2] = self.k * e
        self.out[2:4] = e
        return self.out


@pytest.fixture
def registered():
    snakectl.register("controller", "test_hold", HoldSpec, Hold, summary="a test controller")
    yield
    snakectl.unregister("controller", "test_hold")


def scenario(tmp_path, **extra) -> str:
    data = {
        "name": "hold",
        "duration": 2.0,
        "control_rate_hz": 100.0,
        "controller": {"type": "test_hold", "k": 2.0, "target": TARGET},
        "reference": {"table": [{"t0": 0.0, "t1": 2.0, "v": [0.0, 0.0, 0.0]}]},
        "outputs": {"figures": False},
        **extra,
    }
    path = tmp_path / "hold.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.parametrize("plant", ["kinematic", "mujoco"])
def test_a_registered_controller_runs_through_snakectl_run(registered, tmp_path, plant, capsys):
    out = tmp_path / "run"
    status = snakectl_main(["run", scenario(tmp_path), "--plant", plant, "--out", str(out)])
    assert status == 0, capsys.readouterr()
    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] and s["controller"] == "test_hold" and s["plant"] == plant
    ts = np.load(out / "timeseries.npz")
    e0 = np.asarray(TARGET) - ts["phi"][0]
    assert np.all(np.abs(e0) > 0.1)  # it starts away from the target (the nominal stance)
    np.testing.assert_allclose(ts["phi_error"], TARGET - ts["phi"], atol=1e-12)
    if plant == "kinematic":
        # under the hold, phi moves exactly linearly: e_(k+1) = (1 - k dt) e_k, 200 periods
        np.testing.assert_allclose(ts["phi_error"][-1], e0 * (1 - 2.0 * 0.01) ** 200, rtol=1e-9)
    else:
        # the velocity servos lag the command a little; the shape still converges
        assert np.all(np.abs(ts["phi_error"][-1]) < 0.05 * np.abs(e0)), ts["phi_error"][-1]
        assert "slip" in s["metrics"]


def test_the_registered_controller_is_part_of_the_schema(registered, tmp_path):
    from snakectl.io.errors import ScenarioError

    path = scenario(tmp_path)
    assert snakectl.load_scenario(path).spec.controller.k == 2.0
    with pytest.raises(ScenarioError) as info:
        snakectl.load_scenario(path, **{"controller.kk": 1.0})
    assert info.value.key == "controller.kk" and "did you mean 'k'" in info.value.fix
    with pytest.raises(ScenarioError) as info:  # no time_scaled method: time_scale refused
        snakectl.load_scenario(path, time_scale=2.0)
    assert info.value.key == "time_scale"
    with pytest.raises(ScenarioError) as info:  # no continuous form
        snakectl.load_scenario(path, control_mode="continuous")
    assert info.value.key == "control_mode"


def test_without_registration_the_type_is_refused(tmp_path):
    from snakectl.io.errors import ScenarioError

    with pytest.raises(ScenarioError) as info:
        snakectl.load_scenario(scenario(tmp_path))
    assert info.value.key == "controller.type" and "test_hold" in info.value.problem


def _doc_blocks():
    text = (ROOT / "docs" / "extending.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_walkthrough_in_docs_extending_runs(tmp_path, capsys):
    """The three examples of docs/extending.md, executed as written, then used in scenarios."""
    blocks = _doc_blocks()
    assert len(blocks) == 3
    namespace = {}
    try:
        for code in blocks:
            exec(compile(code, "docs/extending.md", "exec"), namespace)
        path = scenario(
            tmp_path,
            controller={"type": "shape_hold", "k": 2.0, "target": TARGET},
            plant={"type": "lagged_kinematic", "tau_s": 0.1},
            reference={
                "generator": {
                    "type": "slalom",
                    "speed": 0.3,
                    "radius": 3.0,
                    "duration": 0.5,
                    "ramp": 0.0,
                    "rest": 0.0,
                }
            },
        )
        out = tmp_path / "doc"
        assert snakectl_main(["run", path, "--out", str(out)]) == 0, capsys.readouterr()
        s = json.loads((out / "summary.json").read_text())
        assert s["completed"] and s["initial"]["method"] == "shape hold"
        ts = np.load(out / "timeseries.npz")
        # the lag: the measured rate trails the command, and both shrink as the shape converges
        assert np.all(np.abs(ts["phi_dot"][1]) < np.abs(ts["phi_dot_cmd"][1]))
        assert np.linalg.norm(ts["phi_error"][-1]) < 0.1 * np.linalg.norm(ts["phi_error"][0])
        rows = snakectl.load_scenario(path).spec.reference.rows
        assert [r.v[2] for r in rows] == pytest.approx([0.1, -0.1, 0.1, -0.1])
    finally:
        for kind, name in (
            ("controller", "shape_hold"),
            ("plant", "lagged_kinematic"),
            ("generator", "slalom"),
        ):
            if name in snakectl.core.registry.types(kind):
                snakectl.unregister(kind, name)


def test_a_plugin_file_registers_for_the_command_line(tmp_path):
    """``--plugin FILE.py``: the route for a user's own module, in a fresh process."""
    plugin = tmp_path / "my_controllers.py"
    plugin.write_text(_doc_blocks()[0])
    path = scenario(tmp_path, controller={"type": "shape_hold"})
    cli = [sys.executable, "-m", "snakectl.cli"]
    res = subprocess.run([*cli, "validate", "--plugin", str(plugin), path], capture_output=True, text=True)
    assert res.returncode == 0 and "valid" in res.stdout, res.stdout + res.stderr
    res = subprocess.run([*cli, "validate", path], capture_output=True, text=True)
    assert res.returncode == 2 and "shape_hold" in res.stderr and "Traceback" not in res.stderr
    res = subprocess.run(
        [*cli, "validate", "--plugin", str(tmp_path / "nope.py"), path], capture_output=True, text=True
    )
    assert res.returncode == 2 and "plugin" in res.stderr and "Traceback" not in res.stderr


def test_a_bad_generator_or_a_clashing_signal_is_bad_input_not_a_traceback(registered, tmp_path):
    from snakectl.io.errors import ScenarioError
    from snakectl.reference.generators import MotionSpec

    class BrokenSpec(MotionSpec):
        """Rows with a misspelt key."""

        type: Literal["test_broken"] = "test_broken"
        """``test_broken``."""

    def broken_rows(spec):
        return [{"t0": 0.0, "t1": 2.0, "vel": [0.0, 0.0, 0.0]}]

    snakectl.register("generator", "test_broken", BrokenSpec, broken_rows)
    try:
        path = scenario(tmp_path, reference={"generator": {"type": "test_broken"}})
        with pytest.raises(ScenarioError) as info:
            snakectl.load_scenario(path)
        assert info.value.key == "reference.generator" and "test_broken" in info.value.problem
    finally:
        snakectl.unregister("generator", "test_broken")

    class ClashSpec(HoldSpec):
        type: Literal["test_clash"] = "test_clash"
        """``test_clash``."""

    class Clash(Hold):
        signals = snakectl.Signals.of_controller([("phi", 2, "rad")])  # the measured phi's name

    snakectl.register("controller", "test_clash", ClashSpec, Clash)
    try:
        with pytest.raises(ScenarioError) as info:
            snakectl.load_scenario(scenario(tmp_path, controller={"type": "test_clash"}))
        assert info.value.key == "controller.type" and "phi" in info.value.problem
    finally:
        snakectl.unregister("controller", "test_clash")


def test_plant_then_set_both_apply(registered, tmp_path, capsys):
    """``--plant mujoco --set plant.friction=0.5``: the plant is replaced, then the key set."""
    status = snakectl_main(
        ["validate", scenario(tmp_path), "--plant", "mujoco", "--set", "plant.friction=0.5"]
    )
    assert status == 0, capsys.readouterr()
    from snakectl.cli import _overrides, build_parser

    args = build_parser().parse_args(["run", "x.yaml", "--plant", "mujoco", "--set", "plant.friction=0.5"])
    plant = snakectl.load_scenario(scenario(tmp_path), **_overrides(args)).spec.plant
    assert plant.type == "mujoco" and plant.friction == 0.5


def test_a_plugin_module_by_name_from_the_current_folder_and_twice(tmp_path, monkeypatch, capsys):
    (tmp_path / "my_ctl_mod.py").write_text(_doc_blocks()[0])
    path = scenario(tmp_path, controller={"type": "shape_hold"})
    monkeypatch.chdir(tmp_path)
    try:
        status = snakectl_main(["validate", "--plugin", "my_ctl_mod", "--plugin", "my_ctl_mod", path])
        assert status == 0, capsys.readouterr()
    finally:
        if "shape_hold" in snakectl.core.registry.types("controller"):
            snakectl.unregister("controller", "shape_hold")
