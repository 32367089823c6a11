"""Shared helpers of the hostile-input tests (``tests/test_hostile_*.py``): scenarios shortened
from the shipped ones, the real CLI (``cwd`` the test's own folder), and the checks every case
makes on the exit status, stderr and the run folder.

:func:`cli` calls ``snakectl.cli.main`` in this process (a subprocess costs seconds of imports
per case; in-process the fast tier holds every bad-input case) and reports what a subprocess
would: the exit status, stdout, stderr, and an escaping exception as its traceback with status 1.
The first run of a kind in the process (the first on MuJoCo, say) loads the compiled kernels, some
seconds; the cases after it reuse them.
:func:`cli_subprocess` runs ``python -m snakectl.cli`` for what needs a process of its own:
signals, ``--plugin`` (its registrations would stay in this process), the interpreter's exit.

Signals are sent on the run's own announcements (``--progress lines``: ``NAME: phase P``),
never after a sleep; :data:`HOLD_PHASE` holds the run in the phase announced, so that the
signal lands there however loaded the machine is.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import traceback
import warnings
from collections.abc import Iterator, Mapping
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
#: The variable that holds a run in the phase it names (``snakectl.io.run``, a hook for tests).
HOLD_PHASE = "SNAKECTL_TEST_HOLD_PHASE"
#: What RERUN_ENV sets over this process's environment (the rerun binary's analytics off).
CLI_ENV = {"CI": "1", "RERUN_ANALYTICS": "0"}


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


def cli(tmp: Path, *args: str, env: Mapping[str, str] | None = None) -> subprocess.CompletedProcess:
    """``snakectl ARGS`` in the folder ``tmp``, in this process (``snakectl.cli.main``), with
    ``CI``, ``RERUN_ANALYTICS`` and ``env`` set in the environment for the call only; the result
    is the one :func:`cli_subprocess` would give.

    ``--plugin`` is refused: the components a plugin registers would stay registered for every
    later test (use :func:`cli_subprocess`).
    """
    if any(a == "--plugin" or a.startswith("--plugin=") for a in args):
        raise ValueError("--plugin registers into this process for good: use cli_subprocess")
    from snakectl.cli import main

    argv = [sys.executable, "-m", "snakectl.cli", *args]
    out, err = io.StringIO(), io.StringIO()
    with _as_a_process(tmp, {**CLI_ENV, **(env or {})}, list(args)), _warnings_to_stderr():
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = _exit_status(main(list(args)))
            except SystemExit as exc:  # argparse (an error, --help, --version) or sys.exit
                status = _exit_status(exc.code)
            except Exception:  # the interpreter would print the traceback and exit 1
                sys.stderr.write(traceback.format_exc())
                status = 1
    return subprocess.CompletedProcess(argv, status, out.getvalue(), err.getvalue())


def _exit_status(code) -> int:
    """The status ``sys.exit(code)`` gives a process (a message is printed and gives 1)."""
    if code is None or isinstance(code, int):
        return code or 0
    print(code, file=sys.stderr)
    return 1


@contextlib.contextmanager
def _as_a_process(tmp: Path, env: Mapping[str, str], args: list[str]) -> Iterator[None]:
    """Within the block: the current folder ``tmp``, the variables ``env`` set, ``sys.argv`` as
    ``python -m snakectl.cli ARGS`` has it (a summary records it); afterwards all as before, and
    the import path and unraisable hook too (``main`` keeps its hook for the interpreter's exit)."""
    import snakectl.cli

    cwd, saved_env = os.getcwd(), {k: os.environ.get(k) for k in env}
    saved_argv, saved_path, saved_hook = sys.argv, sys.path[:], sys.unraisablehook
    os.chdir(tmp)
    try:
        os.environ.update(env)
        sys.argv = [snakectl.cli.__file__, *args]
        yield
    finally:
        os.chdir(cwd)
        for k, v in saved_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        sys.argv, sys.path[:], sys.unraisablehook = saved_argv, saved_path, saved_hook


#: The warning filters of a fresh interpreter (Python 3.11, no -W option).
_FRESH_FILTERS = [
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, ""),
    ("ignore", PendingDeprecationWarning, ""),
    ("ignore", ImportWarning, ""),
    ("ignore", ResourceWarning, ""),
]


@contextlib.contextmanager
def _warnings_to_stderr() -> Iterator[None]:
    """A warning is printed on stderr under a fresh interpreter's filters, as in a subprocess (not
    recorded by pytest), so that a case that asserts what stderr holds sees it there."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    with warnings.catch_warnings():
        warnings.resetwarnings()
        for action, category, module in reversed(_FRESH_FILTERS):
            warnings.filterwarnings(action, category=category, module=module)
        warnings.showwarning = show
        yield


def cli_subprocess(
    tmp: Path, *args: str, env: Mapping[str, str] | None = None
) -> subprocess.CompletedProcess:
    """``python -m snakectl.cli ARGS`` in the folder ``tmp``, in a process of its own (``env`` over
    RERUN_ENV)."""
    return subprocess.run(
        [sys.executable, "-m", "snakectl.cli", *args],
        capture_output=True,
        text=True,
        cwd=tmp,
        env={**RERUN_ENV, **(env or {})},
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


def run_and_signal(
    tmp: Path, args: list[str], triggers: list[tuple[str, int]], hold: str | None = None
) -> Signalled:
    """Run ``snakectl ARGS --progress lines`` in ``tmp``; for each (announcement, signal) in
    order, send the signal when stderr shows a line ending with that announcement (e.g.
    ``"name: phase loop"``). A trigger the run never announces (it ended first) is not sent.

    ``hold``: a phase each run waits in once it has announced it (:data:`HOLD_PHASE`, up to a
    minute), so that a signal sent on that announcement lands in that phase and not in a later
    one the run moved on to meanwhile."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "snakectl.cli", *args, "--progress", "lines"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp,
        env={**RERUN_ENV, **({HOLD_PHASE: hold} if hold else {})},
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
