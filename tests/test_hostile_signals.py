"""SIGINT and SIGTERM in every phase of a run, twice in a row, and in a batch.

Each case runs the real CLI with ``--progress lines`` and sends the signal when the run
announces the phase it targets (``NAME: phase P``; ``snakectl: phase imports`` before the slow
imports). The run is held in that phase (``SNAKECTL_TEST_HOLD_PHASE``, a hook of
:mod:`snakectl.io.run`) until the signal lands, so that it lands there however loaded the
machine is: exit 130 (SIGINT) or 143 (SIGTERM), no traceback, and a summary saying
``completed: false``, the signal's ``stop_reason`` and that phase as ``stop_phase``, with exactly
the files it lists. Two targets cannot be held: the imports come before any run (held in
``compile``, a late signal stops the run there), and the loop proper is signalled on its first
progress line (held at its announcement it would print none), with 90 % of a long run to go.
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
    RUN_FILES,
    STOP_REASON,
    assert_consistent,
    listing,
    run_and_signal,
    scenario,
)

#: Subprocesses and whole runs: seconds each.
pytestmark = pytest.mark.full

SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM}
#: Long enough that the loop, the figures and the recording each take a noticeable time (the
#: paper's continuous loop at 2 kHz: about 0.4 s for 30 s of simulated time).
LONG_S = 30.0


def _scenario_for(tmp: Path, phase: str) -> Path:
    if phase == "settle":  # the MuJoCo snake settling on its wheels
        return scenario(
            tmp, name="sig", duration=0.5, source=PAPER_MUJOCO, plant={"type": "mujoco", "friction": 1.0}
        )
    if phase in ("imports", "compile"):
        return scenario(tmp, name="sig", duration=0.5)
    return scenario(tmp, name="sig", duration=LONG_S, figures=True)


CASES = [(phase, sig) for phase in ("imports", *PHASES) for sig in SIGNALS]
#: The phase each case holds the run in: the one it signals, but for the imports (before any run:
#: a signal that comes late stops the run in the compile phase, before the first control step)
#: and the loop (signalled on its first progress line, which a held loop would never print).
HOLD = {phase: phase for phase in PHASES if phase != "loop"} | {"imports": "compile"}
FIGURES = RUN_FILES - {"summary.json", "timeseries.npz", "recording.rrd"}


@pytest.mark.parametrize(("phase", "sig"), CASES, ids=[f"{p}-{s}" for p, s in CASES])
def test_signal_in_each_phase_ends_honestly(phase: str, sig: str, tmp_path: Path):
    signum = SIGNALS[sig]
    path = _scenario_for(tmp_path, phase)
    trigger = "snakectl: phase imports" if phase == "imports" else f"sig: phase {phase}"
    if phase == "loop":  # inside the loop proper: its first progress line (the phase also sets up)
        trigger = "control steps)"
    args = ["run", str(path), "--out", "out"]
    r = run_and_signal(tmp_path, args, [(trigger, signum)], hold=HOLD.get(phase))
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
    # held, or in the loop, the signal lands before the summary's write (which would defer it)
    assert s["completed"] is False, s
    assert s["stop_reason"] == STOP_REASON[signum], s
    assert sig in s["stop_message"], s
    stop = s["stop_phase"]
    assert stop in announced, (stop, announced)
    if phase in HOLD:  # the signal landed in the phase the run was held in, and the run stopped there
        assert stop == HOLD[phase] == announced[-1], (stop, phase, announced)
        assert f"during the {stop} phase" in s["stop_message"], s
    else:  # the loop catches its signal and the run goes on writing (unless the loop had just ended)
        assert PHASES.index(stop) >= PHASES.index(phase), (stop, phase)
        assert stop == "loop" or stop == announced[-1], (stop, announced)
    if stop in ("compile", "settle"):
        assert s["files"] == ["recording.rrd"] and s["duration_s"] == 0.0, s
        assert s["metrics"] is None
    elif stop == "loop":  # stopped in the loop proper, after its first progress line
        assert s["files_missing"] == [], s
        assert 0.0 <= s["duration_s"] < LONG_S, s
        assert {"timeseries.npz", "recording.rrd", "fig3_paths.png"} <= set(s["files"]), s
        ts = np.load(out / "timeseries.npz")
        assert ts["t"][-1] == pytest.approx(s["duration_s"])
    else:  # metrics, figures, recording: the files of the phases before it, the rest missing
        assert "recording.rrd" in s["files_missing"], s
        assert "recording.rrd" not in s["files"], s
        before = {"metrics": set(), "figures": {"timeseries.npz"}, "recording": {"timeseries.npz", *FIGURES}}
        assert set(s["files"]) == before[stop], s
        assert set(s["files_missing"]) == {"timeseries.npz", *FIGURES, "recording.rrd"} - before[stop], s
    assert f"{sig} received during the run sig" in r.stderr, shown


def test_double_sigint_while_writing_leaves_no_traceback(tmp_path: Path):
    """Ctrl-C in the loop, then again as the interrupted run starts writing (held in the metrics
    phase until it lands): the writing stops, and the summary says what is missing and why."""
    path = scenario(tmp_path, name="dbl", duration=2 * LONG_S, figures=True)
    triggers = [("control steps)", signal.SIGINT), ("dbl: phase metrics", signal.SIGINT)]
    r = run_and_signal(tmp_path, ["run", str(path), "--out", "out"], triggers, hold="metrics")
    shown = f"exit {r.returncode}\n--- stdout ---\n{r.stdout}\n--- stderr ---\n{r.stderr}"
    assert r.returncode == 130, shown
    assert "Traceback" not in r.stdout + r.stderr, shown
    assert r.sent == ["control steps)", "dbl: phase metrics"], shown
    s = assert_consistent(tmp_path / "out")
    assert s is not None, shown
    assert s["completed"] is False and s["stop_reason"] == "interrupted", s
    assert "recording.rrd" in s["files_missing"], s
    if s["stop_phase"] == "loop":  # the first Ctrl-C stopped the loop; the second, the writing
        assert "; then SIGINT during the metrics phase" in s["stop_message"], s
        assert s["files"] == [] and "timeseries.npz" in s["files_missing"], s
    else:  # the loop (54 s of its 60 to go) had ended when the first landed: it stopped the writing
        assert s["stop_phase"] == "metrics" and "during the metrics phase" in s["stop_message"], s


@pytest.mark.parametrize("sig", list(SIGNALS))
def test_a_signal_stops_the_whole_batch(sig: str, tmp_path: Path):
    """Ctrl-C (or SIGTERM) during the first of two runs stops the batch: the second never runs.
    The first is held in its loop phase until the signal lands."""
    signum = SIGNALS[sig]
    a = scenario(tmp_path, name="a", duration=LONG_S)
    b = scenario(tmp_path, name="b", duration=0.5)
    triggers = [("a: phase loop", signum)]
    r = run_and_signal(tmp_path, ["run", str(a), str(b), "--out", "out"], triggers, hold="loop")
    shown = f"exit {r.returncode}\n--- stdout ---\n{r.stdout}\n--- stderr ---\n{r.stderr}"
    assert r.sent == ["a: phase loop"], shown
    assert r.returncode == EXIT_STATUS[signum], shown
    assert "Traceback" not in r.stdout + r.stderr, shown
    assert listing(tmp_path / "out") == {"a"}, shown
    s = assert_consistent(tmp_path / "out" / "a")
    assert s is not None and s["completed"] is False and s["stop_reason"] == STOP_REASON[signum], s
    # held in the loop phase before its first control step (nothing to write but the recording)
    assert s["stop_phase"] == "loop" and s["duration_s"] == 0.0 and s["files"] == ["recording.rrd"], s
    assert "not run: b" in r.stderr, shown
    assert not r.announced("b"), shown
