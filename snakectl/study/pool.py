"""Where a study's points run: a local pool of worker processes, or a Dask cluster.

Both take the same tasks and give the same replies (:mod:`snakectl.study.worker`); both build
the compiled kernels once before the workers start their points (the pool in its own process,
before it starts any worker; a Dask cluster on one worker at a time), so that no two processes
ever compile into one cache. Their threads put each ``(task, reply)`` on a queue as
the point finishes; the study's driver polls it, so a Ctrl-C there interrupts a poll, never the
executor's own state.
"""

from __future__ import annotations

import os
import queue
import threading
from pathlib import Path

from snakectl.core import signals
from snakectl.study.worker import PointWorker, warm


class Executor:
    """Runs tasks in the background; :meth:`poll` returns each ``(task, reply)`` as it finishes."""

    #: ``pool`` or ``dask``: recorded in ``study.json``.
    kind = "executor"

    def __init__(self):
        self._done: queue.Queue = queue.Queue()
        self._threads: list[threading.Thread] = []
        self._signum: int | None = None

    def start(self, tasks: list[dict], warm_tasks: list[dict], timeout_s: float | None) -> None:
        """Begin: the warm-up tasks (building the kernels) before any point, then every task."""
        raise NotImplementedError

    def _spawn(self, target, *args) -> None:
        th = threading.Thread(target=target, args=args, daemon=True)
        self._threads.append(th)
        th.start()

    def poll(self, timeout: float = 0.2) -> tuple[dict, dict] | None:
        """The next finished ``(task, reply)``, or None if none finished within ``timeout`` s."""
        try:
            return self._done.get(timeout=timeout)
        except queue.Empty:
            return None

    def finished(self) -> bool:
        """True once every thread has ended and every reply was polled."""
        return not any(th.is_alive() for th in self._threads) and self._done.empty()

    def interrupt(self, signum: int) -> None:
        """Stop: no new task starts, and every running point gets ``signum`` (it stops and
        writes its summary); :meth:`poll` then gives the replies of those points."""
        self._signum = signum

    def stopping(self) -> int | None:
        return self._signum

    def close(self) -> None:
        for th in self._threads:
            th.join()

    def describe(self) -> dict:
        return {"kind": self.kind}


class LocalPool(Executor):
    """``workers`` worker processes on this machine, one point at a time each.

    Parameters
    ----------
    workers : int, optional
        Default: the cores this process may use.
    log_dir : Path
        ``worker-N.log`` for each worker's own output.
    """

    kind = "pool"

    def __init__(self, workers: int | None, log_dir: Path):
        super().__init__()
        self.workers = workers or len(os.sched_getaffinity(0))
        self.log_dir = Path(log_dir)
        self._started = 0
        self._lock = threading.Lock()

    def describe(self) -> dict:
        return {"kind": self.kind, "workers": self.workers}

    def _new_worker(self) -> PointWorker:
        with self._lock:
            self._started += 1
            n = self._started
        return PointWorker(self.log_dir / f"worker-{n}.log")

    def start(self, tasks, warm_tasks, timeout_s):
        # the kernels are built here, in this process, before any worker starts: the workers then
        # import in parallel and load them from the cache (no two processes compile into one cache)
        n0 = len(signals.received())
        for w in warm_tasks:
            try:
                warm(w)
            except Exception:  # the point fails the same way in its worker, and its row says why
                pass
            got = signals.received()[n0:]
            if got:  # the short run caught the signal and ended: the study stops before any point
                raise signals.Signalled(got[0])
        todo: queue.Queue = queue.Queue()
        for t in tasks:
            todo.put(t)
        for _ in range(min(self.workers, max(1, len(tasks)))):
            self._spawn(self._drive, todo, timeout_s)

    def _drive(self, todo: queue.Queue, timeout_s) -> None:
        worker = self._new_worker()
        try:
            while self._signum is None:
                try:
                    task = todo.get_nowait()
                except queue.Empty:
                    return
                try:
                    if not worker.alive():  # killed, or ended after its last reply: a new one
                        worker.close()
                        worker = self._new_worker()
                    reply = worker.call(task, timeout_s, stop=self.stopping)
                except Exception as exc:  # the worker could not be started or answered nonsense
                    reply = {
                        "summary": None,
                        "stop_reason": "failed",
                        "error": f"{type(exc).__name__}: {exc}",
                    }
                    worker.close()
                    worker = self._new_worker()
                if not reply.get("not_started"):
                    self._done.put((task, reply))
        finally:
            worker.close()


__all__ = ["Executor", "LocalPool"]
