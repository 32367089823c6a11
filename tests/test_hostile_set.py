"""``--set key=value`` parsed for the key's type: a text field takes the raw text, a number
field refuses a boolean, lists and mappings use YAML flow syntax. An error an override causes
says that the value came from the command line; one it only provokes elsewhere says which
overrides were applied."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hostile import assert_honest_end, assert_refused, base, cli, write

REFUSED = [
    # (id, --set items, key, further words)
    ("duration_true", ["duration=true"], "duration", ("--set duration=true", "boolean")),
    ("rate_yes", ["control_rate_hz=yes"], "control_rate_hz", ("--set control_rate_hz=yes", "boolean")),
    ("gain_text", ["controller.k_g=fast"], "controller.k_g", ("--set controller.k_g=fast", "fast")),
    ("pose_1e308", ["initial.g=[1e308, 0, 0]"], "initial.g[0]", ("--set initial.g=[1e308, 0, 0]", "1000000")),
    ("pose_unbalanced", ["initial.g=[1, 2"], "initial.g", ("--set initial.g=[1, 2", "does not parse")),
    ("flag_maybe", ["outputs.figures=maybe"], "outputs.figures", ("--set outputs.figures=maybe", "boolean")),
    ("pose_two_numbers", ["reference.g0=[0, 0]"], "reference.g0", ("--set reference.g0=[0, 0]",)),
    (
        "provoked_elsewhere",
        ["name=ok", "duration=100"],
        "reference.table",
        ("with --set name=ok, --set duration=100 applied", "ends at t = 0.5"),
    ),
]


@pytest.mark.parametrize(("items", "key", "words"), [c[1:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_validate_refuses_and_blames_the_command_line(items, key: str, words, tmp_path: Path):
    scen = write(tmp_path, base())
    sets = [a for item in items for a in ("--set", item)]
    proc = cli(tmp_path, "validate", str(scen), *sets)
    assert_refused(proc, None, str(scen), f"key '{key}'", *words)
    if key != "reference.table":
        assert "from the command line" in proc.stderr


@pytest.mark.parametrize("command", ["run", "check", "tf-check"])
def test_every_command_refuses_before_running(command: str, tmp_path: Path):
    scen = write(tmp_path, base())
    out = tmp_path / "out"
    args = ["--out", str(out)] if command != "tf-check" else []
    proc = cli(tmp_path, command, str(scen), *args, "--set", "duration=true")
    assert_refused(proc, out, str(scen), "key 'duration'", "--set duration=true")


@pytest.mark.parametrize("text", ["123", "true", "null", "1e3", "[a, b]"])
def test_a_text_field_takes_the_raw_text(text: str, tmp_path: Path):
    proc = cli(tmp_path, "validate", str(write(tmp_path, base())), "--set", f"name={text}")
    assert proc.returncode == 0, proc.stderr
    assert f"valid ({text}: kinematic plant" in proc.stdout, proc.stdout


def test_flow_syntax_for_a_component(tmp_path: Path):
    """Positive control: a mapping for the plant and numbers for the rates, all from --set."""
    scen = write(tmp_path, base())
    sets = ["plant={type: mujoco, kv: 20.0}", "control_mode=zoh", "control_rate_hz=500"]
    proc = cli(tmp_path, "validate", str(scen), *[a for s in sets for a in ("--set", s)])
    assert proc.returncode == 0, proc.stderr
    assert "mujoco plant" in proc.stdout


def test_overridden_run_ends_honestly(tmp_path: Path):
    """Positive control: a numeric name and an exponent-notation rate run, and the summary holds
    them with their types."""
    out = tmp_path / "out"
    proc = cli(
        tmp_path,
        "run",
        str(write(tmp_path, base())),
        "--out",
        str(out),
        "--set",
        "name=123",
        "--set",
        "control_rate_hz=1e3",
    )
    summary = assert_honest_end(proc, out)
    assert summary["scenario"] == "123"
    assert summary["control_rate_hz"] == 1000.0
    assert json.loads((out / "summary.json").read_text())["timing"]["steps"] == 501
