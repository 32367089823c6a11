"""Extending through the public API only: a controller defined here runs on both plants through
``snakectl run``; the walk-through in docs/extending.md runs as written; its metric term, loaded
with ``--plugin``, gives on both plants the numbers of the run's own time series."""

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
    """The examples of docs/extending.md, executed as written in order, then used in scenarios."""
    blocks = _doc_blocks()
    assert len(blocks) == 5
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
        # the metric term: its block last, its value that of every sample (recorded at 100 Hz)
        assert list(s["metrics"])[-1] == "tracking_rms"
        assert s["metrics"]["tracking_rms"]["position_error_rms_m"] == pytest.approx(
            float(np.sqrt(np.mean(np.sum((ts["g"][:, :2] - ts["g_r"][:, :2]) ** 2, axis=1)))), rel=1e-12
        )
    finally:
        for kind, name in (
            ("controller", "shape_hold"),
            ("plant", "lagged_kinematic"),
            ("generator", "slalom"),
            ("metric", "tracking_rms"),
            ("perturbation", "heading_drift"),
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


#: The name of the metric term docs/extending.md defines.
METRIC = "tracking_rms"


@pytest.fixture
def metric_plugin(tmp_path):
    """docs/extending.md's metric term as a plugin file; unregistered afterwards, so that no other
    test's summary has its block."""
    plugin = tmp_path / "my_metrics.py"
    (block,) = [b for b in _doc_blocks() if f'"metric", "{METRIC}"' in b]
    plugin.write_text(block)
    yield str(plugin)
    if METRIC in snakectl.core.registry.types("metric"):
        snakectl.unregister("metric", METRIC)


def _rms_from_timeseries(ts) -> tuple[float, float]:
    """The RMS position (m) and heading (rad) errors of the recorded samples, computed here from g
    and g_r: np.hypot and np.angle, not the term's arithmetic."""
    pos = np.hypot(ts["g"][:, 0] - ts["g_r"][:, 0], ts["g"][:, 1] - ts["g_r"][:, 1])
    head = np.angle(np.exp(1j * (ts["g"][:, 2] - ts["g_r"][:, 2])))
    return float(np.sqrt(np.mean(pos**2))), float(np.sqrt(np.mean(head**2)))


@pytest.mark.parametrize(("plant", "duration"), [("kinematic", 8.0), ("mujoco", 2.0)])
def test_a_metric_term_from_a_plugin_file_gives_the_numbers_of_the_time_series(
    metric_plugin, tmp_path, plant, duration, capsys
):
    """``snakectl run --plugin`` with the documented term, on both plants: its block comes after
    every built-in key (which keep their order), and its RMS errors are those of every control
    sample, recomputed from timeseries.npz recorded at the control rate (the kinematic run over
    more than one chunk; the MuJoCo run, whose recording takes longer, over one)."""
    from snakectl.sim.record import CHUNK

    out = tmp_path / "run"
    # straight_line: paper time slowed down 16 times, at 250 Hz: 4000 control samples a paper second
    argv = ["run", "straight_line", "--plugin", metric_plugin, "--plant", plant, "--out", str(out)]
    argv += ["--set", f"duration={duration}", "--set", "outputs.record_rate_hz=250"]
    assert snakectl_main([*argv, "--set", "outputs.figures=false"]) == 0, capsys.readouterr()
    s = json.loads((out / "summary.json").read_text())
    ts = np.load(out / "timeseries.npz")
    assert s["completed"] and s["plant"] == plant
    assert ts["t"].size == s["timing"]["steps"] == 4000 * duration + 1  # every sample recorded
    assert plant != "kinematic" or ts["t"].size > CHUNK  # folded in more than one chunk
    builtin = [k for k in BASELINE_KEYS["straight_line"] if plant == "mujoco" or k != "slip"]
    assert list(s["metrics"]) == [*builtin, METRIC]
    got = s["metrics"][METRIC]
    assert list(got) == ["position_error_rms_m", "heading_error_rms_rad"]
    pos, head = _rms_from_timeseries(ts)
    assert pos > 1e-3 and head > 1e-4, (pos, head)  # the snake moved away from the reference
    assert got["position_error_rms_m"] == pytest.approx(pos, rel=1e-12, abs=0.0)
    assert got["heading_error_rms_rad"] == pytest.approx(head, rel=1e-12, abs=0.0)


#: The built-in keys of each shipped scenario's metrics block, in order (tests/data).
BASELINE_KEYS = {
    name: list(entry["metrics"])
    for name, entry in json.loads((ROOT / "tests" / "data" / "scenario_metrics.json").read_text())[
        "scenarios"
    ].items()
}


def test_validate_holds_a_bound_on_a_metric_term_to_its_keys(metric_plugin, tmp_path, capsys):
    def check(metric: str, *plugin: str) -> tuple[int, str]:
        expect = [{"metric": metric, "max": 1.0}]
        path = scenario(tmp_path, controller={"type": "tf"}, expect=expect)
        status = snakectl_main(["validate", *plugin, path])
        return status, capsys.readouterr().err

    with_plugin = ("--plugin", metric_plugin)
    assert check(f"metrics.{METRIC}.position_error_rms_m", *with_plugin)[0] == 0
    assert check(f"{METRIC}.heading_error_rms_rad", *with_plugin)[0] == 0
    status, err = check(f"{METRIC}.position_rms", *with_plugin)
    assert status == 2 and "position_error_rms_m" in err and "Traceback" not in err, err
    status, err = check(METRIC, *with_plugin)
    assert status == 2 and "not a number" in err, err
    snakectl.unregister("metric", METRIC)
    status, err = check(f"{METRIC}.position_error_rms_m")  # not registered: no such metric
    assert status == 2 and "not in the summary" in err, err


def test_a_metric_term_named_like_a_key_of_the_block_is_bad_input(tmp_path, capsys):
    """A plugin's term named ``slip`` would replace the slip validation's block: refused before the
    run, as bad input that leaves no folder; a spec with a required field is refused at once."""

    class SlipSpec(snakectl.MetricSpec):
        type: Literal["slip"] = "slip"
        """``slip``."""

    class Count(snakectl.MetricTerm):
        def __init__(self, spec, context):
            self.n = 0

        def add(self, chunk):
            self.n += chunk.t.size

        def result(self):
            return {"samples": self.n}

    snakectl.register("metric", "slip", SlipSpec, Count)
    try:
        out = tmp_path / "run"
        path = scenario(tmp_path, controller={"type": "tf"}, duration=0.2)
        assert snakectl_main(["run", path, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "metric term 'slip'" in err and "Traceback" not in err, err
        assert not out.exists()
    finally:
        snakectl.unregister("metric", "slip")

    class NeedsSpec(snakectl.MetricSpec):
        type: Literal["test_needs"] = "test_needs"
        """``test_needs``."""
        level: float
        """A setting no scenario can give."""

    with pytest.raises(ValueError, match="level"):
        snakectl.register("metric", "test_needs", NeedsSpec, Count)
    assert "test_needs" not in snakectl.core.registry.types("metric")


#: The block of docs/extending.md that defines the perturbation term.
PERTURBATION_BLOCK = 4


@pytest.mark.parametrize(("plant", "duration"), [("kinematic", 4.0), ("mujoco", 1.0)])
def test_a_sensing_perturbation_from_a_plugin_file_runs_in_the_compiled_loop(
    tmp_path, plant, duration, capsys
):
    """``snakectl run --plugin`` with the documented drifting gyro on both plants: the heading the
    controller read is the true one plus b t (recomputed from timeseries.npz), the run went
    through the compiled loop, and with a random walk two seeds read two different headings."""
    plugin = tmp_path / "my_perturbations.py"
    plugin.write_text(_doc_blocks()[PERTURBATION_BLOCK])
    try:
        seen = {}
        for seed, walk in ((0, 0.0), (1, 0.01), (2, 0.01)):
            out = tmp_path / f"run{seed}"
            argv = ["run", "straight_line", "--plugin", str(plugin), "--plant", plant, "--out", str(out)]
            argv += [
                "--set",
                f"duration={duration}",
                "--set",
                "outputs.figures=false",
                "--set",
                f"seed={seed}",
            ]
            argv += ["--set", "perturbations.heading_drift.rate_rad_s=0.01"]
            argv += ["--set", f"perturbations.heading_drift.walk_rad_sqrt_s={walk}"]
            assert snakectl_main(argv) == 0, capsys.readouterr()
            s = json.loads((out / "summary.json").read_text())
            assert s["completed"] and s["timing"]["controller_timing"] == "compiled_loop"
            ts = np.load(out / "timeseries.npz")
            seen[seed] = ts["g_measured"][:, 2] - ts["g"][:, 2]
            if walk == 0.0:
                np.testing.assert_allclose(seen[seed], 0.01 * ts["t"], rtol=1e-9, atol=1e-12)
                np.testing.assert_array_equal(ts["g_measured"][:, :2], ts["g"][:, :2])
        walk1, walk2 = seen[1] - seen[0], seen[2] - seen[0]
        assert np.abs(walk1).max() > 1e-4 and not np.allclose(walk1, walk2)
    finally:
        if "heading_drift" in snakectl.core.registry.types("perturbation"):
            snakectl.unregister("perturbation", "heading_drift")
