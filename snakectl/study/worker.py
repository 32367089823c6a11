"""The process that runs a study's points, and its handle in the process that drives the study.

A worker is a fresh Python interpreter (``python -m snakectl.study.worker``, started as
multiprocessing's ``spawn`` start method starts one: never a fork of a process that has loaded
MuJoCo or rendered), in a session of its own so that a terminal's Ctrl-C reaches the study's
driver only, which then stops each point honestly. It reads one JSON task per line on stdin
and answers one JSON line per task; whatever the runs print goes to its log.

The same handle, :class:`PointWorker`, serves the local pool (one per worker) and a Dask
cluster (one per Dask worker thread), so that a point runs, times out and fails the same way
on both.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

#: Seconds a point stopped by the study's timeout has to write its summary before SIGKILL.
TIMEOUT_GRACE_S = 10.0
#: Seconds a point stopped by a Ctrl-C of the study has to write what it recorded.
INTERRUPT_GRACE_S = 60.0


def run_point(task: dict) -> dict:
    """Run one point in this process: load its scenario, run it into its folder.

    Parameters
    ----------
    task : dict
        ``base`` (scenario file), ``overrides`` (dotted keys to values), ``out`` (run folder),
        ``artifacts`` (``all``, ``failed`` or ``none``: :func:`snakectl.io.run.run_scenario`).

    Returns
    -------
    dict
        ``summary`` (None if the point produced none), ``stop_reason`` and ``error`` when it
        failed before or outside its run, ``wall_s``.
    """
    from snakectl.core import signals
    from snakectl.io.errors import RunWriteError, ScenarioError
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import run_scenario

    t0 = time.perf_counter()
    n0 = len(signals.received())
    reply: dict = {"summary": None}
    try:
        scen = load_scenario(task["base"], task["overrides"])
        reply["summary"] = run_scenario(scen, task["out"], artifacts=task["artifacts"]).summary
    except ScenarioError as exc:  # e.g. a MuJoCo point whose snake cannot settle
        reply.update(stop_reason="bad_input", error=exc.message)
    except RunWriteError as exc:
        reply.update(stop_reason="write_failed", error=exc.message)
    except KeyboardInterrupt:  # a signal before the run began
        got = signals.received()[n0:]
        reason = signals.STOP_SIGNALS.get(got[0] if got else signal.SIGINT, "interrupted")
        reply.update(stop_reason=reason, error="stopped before its run began")
    except Exception as exc:  # a failing point must not take the study down
        reply.update(
            stop_reason="failed", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc()
        )
    reply["wall_s"] = time.perf_counter() - t0
    return reply


#: Control periods of the short run that builds the kernels (:func:`warm`).
WARM_STEPS = 50


def warm(task: dict) -> dict:
    """Compile (or load from the cache) every kernel a point of this kind uses, in this process:
    the point's own scenario, cut to :data:`WARM_STEPS` control periods, run through every phase
    of a run (the loop's kernels and those of the time series' diagnostics) into a temporary
    folder that is then removed."""
    import shutil
    import tempfile

    from snakectl.io.errors import ScenarioError
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import run_scenario

    t0 = time.perf_counter()
    scen = load_scenario(task["base"], task["overrides"])
    short = {
        **task["overrides"],
        "duration": min(scen.spec.duration, WARM_STEPS * scen.dt / scen.first_scale),
        # every control instant recorded: the short run is never too short for its record rate
        "outputs.record_rate_hz": scen.spec.control_rate_hz,
    }
    try:
        scen = load_scenario(task["base"], short)
    except ScenarioError:  # the point cannot be cut short: its worker builds what it needs
        return {"warm_s": time.perf_counter() - t0, "skipped": True}
    tmp = tempfile.mkdtemp(prefix="snakectl-warm-")
    try:
        run_scenario(scen, Path(tmp) / "run", artifacts="none")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"warm_s": time.perf_counter() - t0}


_TASKS = {"warm": warm}


def _watch_parent(ppid: int) -> None:
    # a worker whose driver died (SIGKILL) must not run on alone
    while True:
        time.sleep(1.0)
        if os.getppid() != ppid:
            os._exit(3)


def main() -> int:
    """The worker's loop: a task per line in, a reply per line out, until stdin closes."""
    proto = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    os.dup2(2, 1)  # a run's prints go to the log, not into the protocol
    from snakectl.core import signals

    signals.install()
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    # imported before the first task, and said so: a point's time limit counts its run, not the
    # interpreter's start
    import snakectl.io.loading
    import snakectl.io.run  # noqa: F401

    proto.write(json.dumps({"ready": True}) + "\n")
    while True:
        # a signal between points (a time limit that fired as the point ended, a Ctrl-C) is
        # noted and dropped: it must neither end the worker nor stop the next point
        with signals.deferred():
            line = sys.stdin.readline()
        if not line:
            return 0
        task = json.loads(line)
        reply = _TASKS.get(task.get("kind"), run_point)(task)
        with signals.deferred():  # the reply goes out whole
            proto.write(json.dumps(reply) + "\n")


class PointWorker:
    """A worker process and the means to run a point in it with a time limit.

    Parameters
    ----------
    log : Path
        The worker's stderr (and stdout) is appended here.
    """

    def __init__(self, log: Path):
        self.log_path = Path(log)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "snakectl.study.worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            start_new_session=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        self._buf = b""
        self._ready = False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def signal(self, signum: int) -> None:
        """Send a signal to the worker (a running point then stops and writes its summary)."""
        if self.alive():
            self.proc.send_signal(signum)

    def _read_line(self, timeout: float) -> bytes | None:
        end = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        while b"\n" not in self._buf:
            left = end - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([fd], [], [], min(left, 0.2))
            if ready:
                data = os.read(fd, 1 << 16)
                if not data:
                    return None  # the worker closed its end: it is gone
                self._buf += data
            elif not self.alive():
                return None
        line, _, self._buf = self._buf.partition(b"\n")
        return line

    def call(self, task: dict, timeout_s: float | None = None, stop=None) -> dict:
        """Send a task and wait for its reply.

        Parameters
        ----------
        task : dict
        timeout_s : float, optional
            Wall-clock limit, s: past it the worker gets SIGTERM (the point stops and writes its
            summary), and SIGKILL :data:`TIMEOUT_GRACE_S` later.
        stop : callable, optional
            ``stop()`` returns a signal number once the study is being stopped (Ctrl-C): the
            worker gets that signal, and SIGKILL :data:`INTERRUPT_GRACE_S` later.

        Returns
        -------
        dict
            The worker's reply, or a reply saying why there is none (``stop_reason``
            ``timeout`` or ``worker_died``); ``timed_out`` is True past the time limit; ``wall_s``.
        """
        start = time.monotonic()
        reply = self._call(task, timeout_s, stop)
        reply.setdefault("wall_s", time.monotonic() - start)  # a point that gave no reply
        return reply

    def _wait_ready(self, stop) -> bool:
        """Wait for the worker's start (its imports); False if it ended or the study stopped."""
        while not self._ready:
            line = self._read_line(0.2)
            if line is not None:
                self._ready = json.loads(line).get("ready", False)
            elif not self.alive() or (stop is not None and stop() is not None):
                return False
        return True

    def _call(self, task: dict, timeout_s: float | None, stop) -> dict:
        if not self._wait_ready(stop):
            if self.alive():  # the study stopped while the worker was starting: nothing ran
                self.proc.kill()
                self.proc.wait()
                return {"summary": None, "not_started": True}
            return self._died(False, timeout_s)
        try:
            self.proc.stdin.write((json.dumps(task) + "\n").encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, ValueError):  # the worker had ended (ValueError: pipe closed)
            return self._died(False, timeout_s)
        start = time.monotonic()
        deadline = None if timeout_s is None else start + timeout_s
        kill_at = None
        timed_out = False
        while True:
            line = self._read_line(0.2)
            if line is not None:
                reply = json.loads(line)
                reply["timed_out"] = timed_out
                return reply
            now = time.monotonic()
            if not self.alive() and b"\n" not in self._buf:
                return self._died(timed_out, timeout_s)
            signum = stop() if stop is not None else None
            if kill_at is None and signum is not None:
                self.signal(signum)
                kill_at = now + INTERRUPT_GRACE_S
            elif kill_at is None and deadline is not None and now > deadline:
                timed_out = True
                self.signal(signal.SIGTERM)
                kill_at = now + TIMEOUT_GRACE_S
            elif kill_at is not None and now > kill_at:
                self.proc.kill()
                self.proc.wait()
                return self._died(timed_out, timeout_s)

    def _died(self, timed_out: bool, timeout_s) -> dict:
        code = self.proc.wait()
        how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit status {code}"
        if timed_out:
            return {
                "summary": None,
                "stop_reason": "timeout",
                "error": f"passed timeout_s = {timeout_s:g} s and did not stop when asked: killed ({how})",
                "timed_out": True,
            }
        return {
            "summary": None,
            "stop_reason": "worker_died",
            "error": f"the worker process ended ({how}) while running the point; its folder keeps what "
            f"it wrote, and the worker's log is {self.log_path}",
            "timed_out": False,
        }

    def close(self) -> None:
        """Let the worker finish (stdin closed), or kill it if it does not within 5 s."""
        if self.proc.stdin and not self.proc.stdin.closed:
            try:
                self.proc.stdin.close()
            except OSError:
                pass
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()
        self._log.close()


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["INTERRUPT_GRACE_S", "TIMEOUT_GRACE_S", "PointWorker", "main", "run_point", "warm"]
