"""SIGINT and SIGTERM in every phase of a run, twice in a row, and in a batch.

Each case runs the real CLI with ``--progress lines`` and sends the signal when the run
announces the phase it targets (``NAME: phase P``; ``snakectl: phase imports`` before the slow
imports). A phase can end before the signal lands; the case then still holds the run to the
invariant: exit 130 (SIGINT) or 143 (SIGTERM), no traceback, and a folder that is either no
result or a summary saying ``completed: false``, the signal's ``stop_reason`` and the phase it
stopped in, with exactly the files it lists.
"""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest
from hostile_cli import (
    EXIT_STATUS,
    PAPER_MUJOCO,
    PHASES,
    STOP_REASON,
    assert_consistent,
    listing,
    run_and_signal,
    scenario,
)

#: Subprocesses and whole runs: seconds each.
pytestmark = pytest.mark.slow

SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM}
#: Long enough that the loop, the figures and the recording each take a noticeable time (the
#: paper's continuous loop at 2 kHz: about 0.4 s for 30 s of simulated time).
LONG_S = 30.0


def _scenario_for(tmp: Path, phase: str) -> Path:
    if phase == "settle":  # the MuJoCo snake settling on its wheels, made long enough to hit
        return scenario(
            tmp,
            name="sig",
            duration=0.5,
            source=PAPER_MUJOCO,
            plant={"type": "mujoco", "friction": 1.0, "settle_s": 20.0},
        )
    if phase in ("imports", "compile"):
        return scenario(tmp, name="sig", duration=0.5)
    return scenario(tmp, name="sig", duration=LONG_S, figures=True)


CASES = [(phase, sig) for phase in ("imports", *PHASES) for sig in SIGNALS]


@pytest.mark.parametrize(("phase", "sig"), CASES, ids=[f"{p}-{s}" for p, s in CASES])
def test_signal_in_each_phase_ends_honestly(phase: str, sig: str, tmp_path: Path):
    signum = SIGNALS[sig]
    path = _scenario_for(tmp_path, phase)
    trigger = "snakectl: phase imports" if phase == "imports" else f"sig: phase {phase}"
    if phase == "loop":  # inside the loop proper: its first progress line (the phase also sets up)
        trigger = "control steps)"
    r = run_and_signal(tmp_path, ["run", str(path), "--out", "out"], [(trigger, signum)])
    shown = f"exit {r.returncode}\n--- stdout ---\n{r.stdout}\n--- stderr ---\n{r.stderr}"
    assert r.sent == [trigger], f"the run never announced {trigger!r}\n{shown}"
    assert r.returncode == EXIT_STATUS[signum], shown
    assert "Traceback" not in r.stdout + r.stderr, shown
    out = tmp_path / "out"
    announced = r.announced("sig")
    s = assert_consistent(out)
    if s is None:  # only a signal before the run began leaves no result
        assert phase == "imports" and not announced, shown
        assert not out.exists() or not listing(out), shown
        assert f"{sig} received outside a run" in r.stderr, shown
        return
    if s["completed"]:  # the signal came while summary.json was written (deferred): a whole result
        assert phase == "recording" and announced[-1] == "recording", shown
        assert "recording.rrd" in s["files"] and not s["files_missing"], s
        return
    assert s["stop_reason"] == STOP_REASON[signum], s
    assert sig in s["stop_message"], s
    stop = s["stop_phase"]
    assert stop in announced, (stop, announced)
    if phase != "imports":
        assert PHASES.index(stop) >= PHASES.index(phase), (stop, phase)
    # the loop catches its signal and the run goes on writing; anywhere else the run stops there
    assert stop == "loop" or stop == announced[-1], (stop, announced)
    if stop in ("compile", "settle"):
        assert s["files"] == ["recording.rrd"] and s["duration_s"] == 0.0, s
        assert s["metrics"] is None
    elif stop == "loop" and s["files"] == ["recording.rrd"]:  # before the first control step
        assert phase != "loop" and s["duration_s"] == 0.0, s
    elif stop == "loop":
        assert s["files_missing"] == [], s
        assert 0.0 <= s["duration_s"] < LONG_S, s
        assert {"timeseries.npz", "recording.rrd", "fig3_paths.png"} <= set(s["files"]), s
        ts = np.load(out / "timeseries.npz")
        assert ts["t"][-1] == pytest.approx(s["duration_s"])
    else:  # metrics, figures, recording: the recording at least was not written
        assert "recording.rrd" in s["files_missing"], s
        assert "recording.rrd" not in s["files"], s
        assert f"during the {stop} phase" in s["stop_message"], s
    assert f"{sig} received during the run sig" in r.stderr, shown


def test_double_sigint_while_writing_leaves_no_traceback(tmp_path: Path):
    """Ctrl-C in the loop, then again as the interrupted run starts writing: the writing stops,
    the summary says what is missing and why (or, if the writing had finished, is complete)."""
    path = scenario(tmp_path, name="dbl", duration=2 * LONG_S, figures=True)
    triggers = [("control steps)", signal.SIGINT), ("dbl: phase metrics", signal.SIGINT)]
    r = run_and_signal(tmp_path, ["run", str(path), "--out", "out"], triggers)
    shown = f"exit {r.returncode}\n--- stdout ---\n{r.stdout}\n--- stderr ---\n{r.stderr}"
    assert r.returncode == 130, shown
    assert "Traceback" not in r.stdout + r.stderr, shown
    assert r.sent[:1] == ["control steps)"], shown
    s = assert_consistent(tmp_path / "out")
    assert s is not None, shown
    assert s["completed"] is False and s["stop_reason"] == "interrupted", s
    if s["stop_phase"] == "loop" and len(r.sent) == 2 and "; then SIGINT" in s["stop_message"]:
        assert s["files_missing"], s  # the second Ctrl-C cut the writing short, and it says so
        assert "recording.rrd" in s["files_missing"], s
        assert "then SIGINT during the " in s["stop_message"], s


@pytest.mark.parametrize("sig", list(SIGNALS))
def test_a_signal_stops_the_whole_batch(sig: str, tmp_path: Path):
    """Ctrl-C (or SIGTERM) during the first of two runs stops the batch: the second never runs."""
    signum = SIGNALS[sig]
    a = scenario(tmp_path, name="a", duration=LONG_S)
    b = scenario(tmp_path, name="b", duration=0.5)
    r = run_and_signal(tmp_path, ["run", str(a), str(b), "--out", "out"], [("a: phase loop", signum)])
    shown = f"exit {r.returncode}\n--- stdout ---\n{r.stdout}\n--- stderr ---\n{r.stderr}"
    assert r.sent == ["a: phase loop"], shown
    assert r.returncode == EXIT_STATUS[signum], shown
    assert "Traceback" not in r.stdout + r.stderr, shown
    assert listing(tmp_path / "out") == {"a"}, shown
    s = assert_consistent(tmp_path / "out" / "a")
    assert s is not None and s["completed"] is False and s["stop_reason"] == STOP_REASON[signum], s
    assert "not run: b" in r.stderr, shown
    assert not r.announced("b"), shown
