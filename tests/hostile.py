"""Helpers shared by the hostile-input tests (``tests/test_hostile_*.py``) that mutate a
scenario: a short valid scenario, dotted edits, and the assertions on a refusal or an honest
end. The CLI (in this process, as a subprocess would report it) is :mod:`hostile_cli`'s.

Imported as a local module, like ``conftest``.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import yaml
from hostile_cli import cli, shown

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
EXIT_BAD_INPUT = 2


def base(name: str = "hostile_base") -> dict:
    """The paper's scenario shortened to 0.5 s (two rows), figures off, no expect: bounds (the
    paper's name windows and breakpoints of its nine-row table): quick to run."""
    data = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    data["name"] = name
    data["duration"] = 0.5
    data["reference"]["table"] = [
        {"t0": 0.0, "t1": 0.25, "v": [0.0, 0.0, 0.0]},
        {"t0": 0.25, "t1": 0.5, "v": [0.6, 0.0, 0.0], "dv_dt": [0.0, 0.0, 0.05]},
    ]
    data["outputs"]["figures"] = False
    data["expect"] = []
    return data


def mujoco_base() -> dict:
    """The base on the MuJoCo plant (zoh at 500 Hz, the default 1 ms timestep)."""
    data = base()
    data.update(plant={"type": "mujoco"}, control_mode="zoh", control_rate_hz=500.0)
    return data


def set_key(data: dict, dotted: str, value) -> dict:
    """Set a dotted key (``plant.friction``) in place, creating mappings on the way; returns data."""
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value
    return data


def write(tmp: Path, data, name: str = "scenario.yaml") -> Path:
    """Write a scenario (a mapping, or raw text/bytes) into tmp."""
    p = tmp / name
    if isinstance(data, bytes):
        p.write_bytes(data)
    elif isinstance(data, str):
        p.write_text(data, encoding="utf-8")
    else:
        p.write_text(yaml.safe_dump(copy.deepcopy(data), sort_keys=False), encoding="utf-8")
    return p


def assert_refused(proc, out: Path | None, *names: str) -> None:
    """Exit 2, no traceback, one paragraph with a fix that contains every name (file, key,
    argument, words of the problem), and no run folder at out."""
    text = shown(proc)
    assert proc.returncode == EXIT_BAD_INPUT, text
    assert "Traceback" not in proc.stdout + proc.stderr, text
    err = proc.stderr.strip()
    assert "Fix:" in err, text
    assert len(err.splitlines()) == 1, f"not one paragraph\n{text}"
    for name in names:
        assert name in err, f"{name!r} is not named\n{text}"
    if out is not None:
        assert not out.exists(), f"{out} was written\n{text}"


def assert_honest_end(proc, out: Path) -> dict:
    """A run that ended honestly: exit 0 with ``completed: true``, or exit 1 with
    ``completed: false`` and a stop reason; returns the summary."""
    text = shown(proc)
    assert "Traceback" not in proc.stdout + proc.stderr, text
    assert proc.returncode in (0, 1), text
    summary = json.loads((out / "summary.json").read_text())
    if proc.returncode == 0:
        assert summary["completed"] is True, text
    else:
        assert summary["completed"] is False and summary["stop_reason"], text
    return summary


__all__ = [
    "EXIT_BAD_INPUT",
    "ROOT",
    "assert_honest_end",
    "assert_refused",
    "base",
    "cli",
    "mujoco_base",
    "set_key",
    "shown",
    "write",
]
