"""``expect:`` entries checked when the file is read: the metric exists for a run of this plant
and controller (slip metrics only with a slip log, z metrics only with a z), at least one
bound, min <= max, window and breakpoint indices within the reference table, not both. Each
refusal names ``expect[i]``; a positive control runs ``check`` with one bound of every kind and
holds the metric catalogue to a real summary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from snakectl.analysis.checks import expect_problem
from snakectl.io.schema import ExpectSpec

from hostile import assert_refused, base, cli, write


def _with(*entries: dict, controller: dict | None = None) -> dict:
    data = base()
    data["expect"] = list(entries)
    if controller is not None:
        data.update(controller=controller, control_mode="zoh", control_rate_hz=500.0)
    return data


OK = {"metric": "completed", "equals": True}
UNDULATION = {"type": "undulation"}

CASES = [
    # (id, scenario, key, words of the problem)
    (
        "unknown_metric",
        _with({"metric": "z_norm_maxx", "max": 1.0}),
        "expect[0].metric",
        "not in the summary",
    ),
    (
        "slip_on_kinematic",
        _with({"metric": "slip.liftoff_fraction_max", "max": 0.0}),
        "expect[0].metric",
        "slip log",
    ),
    (
        "z_without_z",
        _with({"metric": "z_norm_max", "max": 1.0}, controller=UNDULATION),
        "expect[0].metric",
        "needs an error z",
    ),
    ("no_bound", _with({"metric": "z_norm_max"}), "expect[0]", "none of min, max and equals"),
    ("min_above_max", _with({"metric": "z_norm_max", "min": 2.0, "max": 1.0}), "expect[0].min", "above max"),
    (
        "window_out_of_range",
        _with({"metric": "z_norm_max", "window": 2, "max": 1.0}),
        "expect[0].window",
        "0 to 1",
    ),
    (
        "breakpoint_out_of_range",
        _with({"metric": "jump_ratio", "breakpoint": 1, "max": 2.0}),
        "expect[0].breakpoint",
        "0 to 0",
    ),
    (
        "window_and_breakpoint",
        _with({"metric": "jump", "window": 0, "breakpoint": 0, "max": 1.0}),
        "expect[0]",
        "both a window and a breakpoint",
    ),
    (
        "breakpoint_metric_in_window",
        _with({"metric": "jump_ratio", "window": 0, "max": 2.0}),
        "expect[0].metric",
        "window",
    ),
    (
        "breakpoint_without_z",
        _with({"metric": "jump", "breakpoint": 0, "max": 1.0}, controller=UNDULATION),
        "expect[0].breakpoint",
        "no z",
    ),
    (
        "second_entry_named",
        _with(OK, {"metric": "phi_abs_max_rad.x", "max": 3.0}),
        "expect[1].metric",
        "sub-keys",
    ),
    ("slip_sub_key_unknown_on_mujoco", None, "expect[0].metric", "metrics.slip"),
]


def _mujoco_slip_typo() -> dict:
    data = _with({"metric": "slip.worst_wheel_lateral_rms", "max": 1.0})
    data.update(plant={"type": "mujoco"}, control_mode="zoh", control_rate_hz=500.0)
    return data


@pytest.mark.parametrize(("data", "key", "words"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_validate_refuses_entry(data, key: str, words: str, tmp_path: Path):
    scen = write(tmp_path, _mujoco_slip_typo() if data is None else data)
    proc = cli(tmp_path, "validate", str(scen))
    assert_refused(proc, None, str(scen), f"key '{key}'", words)


def test_check_refuses_before_running(tmp_path: Path):
    scen = write(tmp_path, CASES[0][1])
    out = tmp_path / "out"
    assert_refused(cli(tmp_path, "check", str(scen), "--out", str(out)), out, str(scen), "expect[0].metric")


ALL_KINDS = [
    {"metric": "completed", "equals": True},
    {"metric": "z_norm_max", "max": 1e3},
    {"metric": "metrics.position_error_max_m", "min": 0.0},
    {"metric": "z_decay_rate", "window": 1, "min": -1e3, "max": 1e3},
    {"metric": "jump_ratio", "breakpoint": 0, "max": 1e12},
    {"metric": "transversality_along_run.sigma_min_H_min", "min": 0.0},
    {"metric": "timing.steps", "min": 1001, "max": 1001},
]


def test_every_kind_of_bound_holds_on_a_real_run(tmp_path: Path):
    """Positive control: bounds of every kind validate, ``check`` holds them on the run, and
    every number in the real summary is a metric the validation accepts (the catalogue is not
    narrower than what a run writes)."""
    out = tmp_path / "out"
    proc = cli(tmp_path, "check", str(write(tmp_path, _with(*ALL_KINDS))), "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"all {len(ALL_KINDS)} expectations hold" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    n_windows = len(summary["metrics"]["windows"])

    def leaves(node, path):
        for k, v in node.items():
            if isinstance(v, dict):
                yield from leaves(v, (*path, k))
            elif isinstance(v, int | float | bool | str) and k not in ("windows", "breakpoints"):
                yield ".".join((*path, k)), v

    skip = ("versions", "files", "command", "scenario_file", "timeseries_units")  # not results
    paths = [(p, v) for p, v in leaves(summary, ()) if p.split(".")[0] not in skip]
    assert {"metrics.z_norm_max", "completed"} <= {p for p, _ in paths}
    for p, v in paths:  # a text is bounded by equals (min and max cannot order it)
        e = ExpectSpec(metric=p, equals=v) if isinstance(v, str) else ExpectSpec(metric=p, min=0.0)
        assert expect_problem(e, has_z=True, has_slip=False, n_windows=n_windows) is None, p
    for k, w in enumerate(summary["metrics"]["windows"]):
        for name in w:
            e = ExpectSpec(metric=name, window=k, min=0.0)
            assert expect_problem(e, has_z=True, has_slip=False, n_windows=n_windows) is None, name
    for name in summary["metrics"]["breakpoints"][0]:
        e = ExpectSpec(metric=name, breakpoint=0, min=0.0)
        assert expect_problem(e, has_z=True, has_slip=False, n_windows=n_windows) is None, name
