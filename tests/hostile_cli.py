"""Shared helpers of the hostile-input tests (``tests/test_hostile_*.py``): scenarios shortened
from the shipped ones, the real CLI in a subprocess (``cwd`` the test's own folder), and the
checks every case makes on the exit status, stderr and the run folder.

Signals are sent on the run's own announcements (``--progress lines``: ``NAME: phase P``),
never after a sleep.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from conftest import RERUN, RERUN_ENV, ROOT

PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
PAPER_MUJOCO = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco.yaml"
#: What the CLI writes into a run folder (``snakectl.io.run.RUN_FILES``), spelled out here so
#: that a change there is a change the tests notice.
RUN_FILES = {"summary.json", "timeseries.npz", "recording.rrd", "fig2_z_norm.png", "fig3_paths.png"}
RUN_FILES |= {"fig4_shape.png"}
PHASES = ("compile", "settle", "loop", "metrics", "figures", "recording")
EXIT_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}
STOP_REASON = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}
#: Long enough for a run of a few seconds; a test that waits longer has hung.
TIMEOUT_S = 300


def scenario(
    tmp: Path,
    name: str = "hostile",
    duration: float = 0.5,
    figures: bool = False,
    file: str | None = None,
    source: Path = PAPER,
    **keys,
) -> Path:
    """A shipped scenario shortened to ``duration`` s (a two-row table covering it), written as
    ``tmp/FILE`` (default ``NAME.yaml``); ``keys`` replace top-level keys."""
    data = yaml.safe_load(source.read_text(encoding="utf-8"))
    data["name"] = name
    data["duration"] = duration
    data["reference"]["table"] = [
        {"t0": 0.0, "t1": duration / 2, "v": [0.0, 0.0, 0.0]},
        {"t0": duration / 2, "t1": duration, "v": [0.6, 0.0, 0.0], "dv_dt": [0.0, 0.0, 0.05]},
    ]
    data["outputs"]["figures"] = figures
    data.pop("expect", None)
    data.update(keys)
    path = tmp / (file or f"{name if _plain(name) else 'scenario'}.yaml")
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8")
    return path


def _plain(name: str) -> bool:
    return bool(name) and name.isascii() and all(c.isalnum() or c in "_-." for c in name) and len(name) < 60


def cli(tmp: Path, *args: str) -> subprocess.CompletedProcess:
    """``python -m snakectl.cli ARGS`` in the folder ``tmp``."""
    return subprocess.run(
        [sys.executable, "-m", "snakectl.cli", *args],
        capture_output=True,
        text=True,
        cwd=tmp,
        env=RERUN_ENV,
        timeout=TIMEOUT_S,
    )


def shown(proc) -> str:
    return f"exit {proc.returncode}\n--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"


def assert_exit(proc, status: int) -> None:
    """The exit status, and no traceback anywhere."""
    assert proc.returncode == status, shown(proc)
    assert "Traceback" not in proc.stdout + proc.stderr, shown(proc)


def assert_bad_input(proc, *names: str) -> None:
    """Exit 2 with a message naming each of ``names`` (file, key) and a fix."""
    assert_exit(proc, 2)
    for n in names:
        assert n in proc.stderr, f"{n!r} is not named\n{shown(proc)}"
    assert "Fix:" in proc.stderr, shown(proc)


def listing(folder: Path) -> set[str]:
    """Every entry of ``folder`` (empty if it does not exist)."""
    return {p.name for p in folder.iterdir()} if folder.exists() else set()


def tree(root: Path) -> set[str]:
    """Every path under ``root``, relative."""
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text(encoding="utf-8"))


def verify_recording(rrd: Path) -> None:
    res = subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True, env=RERUN_ENV)
    assert res.returncode == 0, res.stdout + res.stderr


def assert_consistent(folder: Path, foreign: set[str] = frozenset()) -> dict | None:
    """A run folder is either no result (no summary.json and none of the run's files) or a
    summary with exactly the files it lists, none of those it says are missing, no temporary
    files, and a recording that rerun can load; ``foreign``: files the user put there.

    Returns the summary (None for no result).
    """
    names = listing(folder) - set(foreign)
    assert not any(n.endswith(".tmp") for n in names), names
    if "summary.json" not in names:
        assert not (names & RUN_FILES), f"files without a summary in {folder}: {names}"
        return None
    s = summary(folder)
    assert names == {"summary.json", *s["files"]}, (names, s["files"])
    assert not set(s.get("files_missing", [])) & names, s
    if "recording.rrd" in names:
        verify_recording(folder / "recording.rrd")
    return s


@dataclass
class Signalled:
    """A run signalled on its own announcement: what it printed and left."""

    returncode: int
    stdout: str
    stderr: str
    lines: list[str]
    """stderr, line by line, up to the end."""
    sent: list[str]
    """The announcement each signal was sent on."""

    def announced(self, label: str) -> list[str]:
        """The phases announced as ``LABEL: phase P``, in order."""
        return [ln.split(": phase ", 1)[1].strip() for ln in self.lines if ln.startswith(f"{label}: phase ")]


def run_and_signal(tmp: Path, args: list[str], triggers: list[tuple[str, int]]) -> Signalled:
    """Run ``snakectl ARGS --progress lines`` in ``tmp``; for each (announcement, signal) in
    order, send the signal when stderr shows a line ending with that announcement (e.g.
    ``"name: phase loop"``). A trigger the run never announces (it ended first) is not sent."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "snakectl.cli", *args, "--progress", "lines"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp,
        env=RERUN_ENV,
    )
    lines, sent = [], []
    pending = list(triggers)
    try:
        for line in proc.stderr:
            lines.append(line)
            if pending and line.rstrip("\n").endswith(pending[0][0]):
                what, signum = pending.pop(0)
                proc.send_signal(signum)
                sent.append(what)
        stdout = proc.stdout.read()
        proc.wait(timeout=TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return Signalled(proc.returncode, stdout, "".join(lines), lines, sent)
