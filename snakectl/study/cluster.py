"""A study's points on a running Dask distributed scheduler (``--scheduler ADDRESS``).

Each Dask worker thread keeps one :class:`~snakectl.study.worker.PointWorker` of its own and
runs the points it is given there, with the study's time limit: a point behaves as it does in
the local pool. The kernels are built on one worker before the others start: the warm-up task
goes to the workers one at a time. Run folders are written where the task says, so the study's
folder must be on a file system the workers share (as a cluster's home or scratch space is);
the rows come back to this process either way.

A Dask scheduler runs whatever code its clients send it: one reachable beyond a trusted network
must require TLS with client certificates (``security``: a YAML file of
:class:`distributed.security.Security`'s settings, or Dask's own ``distributed.comm.tls``
configuration, used when the address starts with ``tls://``).
"""

from __future__ import annotations

import signal
import tempfile
import threading
from pathlib import Path

from snakectl.study.pool import Executor
from snakectl.study.worker import PointWorker

_local = threading.local()
_all: list[PointWorker] = []
_lock = threading.Lock()
#: The sweeps (their ids) stopped by a Ctrl-C: their points not yet started here start no run.
_stopped: set[str] = set()


def _worker_here() -> PointWorker:
    w = getattr(_local, "worker", None)
    if w is None or not w.alive():
        log = Path(tempfile.gettempdir()) / f"snakectl-dask-worker-{threading.get_ident()}.log"
        w = _local.worker = PointWorker(log)
        with _lock:
            _all.append(w)
    return w


def run_on_worker(task: dict, timeout_s: float | None) -> dict:
    """The Dask task: run ``task`` in this thread's worker process (started on first use)."""
    if task.get("sweep") in _stopped:
        return {"summary": None, "not_started": True}
    if task.get("kind") == "warm":
        return _worker_here().call(task)
    return _worker_here().call(task, timeout_s)


def interrupt_workers(signum: int, sweep: str) -> int:
    """Ctrl-C of the study ``sweep``: its points not started here start no run, and every
    worker process of this Dask worker gets ``signum`` (a running point stops and writes its
    summary, which its reply brings back)."""
    with _lock:
        _stopped.add(sweep)
        alive = [w for w in _all if w.alive()]
    for w in alive:
        w.signal(signum)
    return len(alive)


#: The keys a ``--security`` file may hold (:class:`distributed.security.Security`).
SECURITY_KEYS = ("tls_ca_file", "tls_client_cert", "tls_client_key", "require_encryption", "tls_min_version")


def load_security(path: str | None):
    """The TLS settings for the client: from a YAML file of :data:`SECURITY_KEYS`, or (None)
    Dask's own configuration. Paths in the file are relative to it.

    Raises
    ------
    ScenarioError
        A file that does not hold such a mapping.
    """
    from distributed.security import Security

    from snakectl.io.errors import ScenarioError
    from snakectl.io.loading import read_mapping

    if path is None:
        try:
            return Security()
        except Exception as exc:  # Dask's own configuration names files that are not there, ...
            raise ScenarioError(
                "--security",
                None,
                f"Dask's TLS configuration cannot be used ({exc}).",
                "give --security FILE, or correct distributed.comm.tls in ~/.config/dask/.",
            ) from None
    p, _, data = read_mapping(
        path, "a YAML file with tls_ca_file, tls_client_cert, tls_client_key", kind=None
    )
    unknown = sorted(set(data) - set(SECURITY_KEYS))
    if unknown:
        raise ScenarioError(
            str(p),
            unknown[0],
            "is not a TLS setting snakectl passes to Dask.",
            f"use only {', '.join(SECURITY_KEYS)}.",
        )
    kwargs = {}
    for k, v in data.items():
        if k.endswith(("_file", "_cert", "_key")):
            f = (p.parent / str(v)).resolve()
            if not f.is_file():
                raise ScenarioError(
                    str(p),
                    k,
                    f"{v!r} is not a file (looked for {f}).",
                    "give the path of the PEM file, relative to the security file.",
                )
            v = str(f)
        kwargs[k] = v
    try:
        return Security(**kwargs)
    except Exception as exc:
        raise ScenarioError(
            str(p),
            None,
            f"Dask refuses these TLS settings ({exc}).",
            "correct the values (snakectl/studies/README.md).",
        ) from None


class DaskExecutor(Executor):
    """The points on the Dask scheduler at ``address``, streamed back as they finish.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``tls://HOST:PORT``.
    security : distributed.security.Security
    """

    kind = "dask"

    def __init__(self, address: str, security):
        from distributed import Client

        super().__init__()
        self.address = address
        self.client = Client(address, security=security, timeout="20s", set_as_default=False)
        self._futures: list = []
        self._by_key: dict = {}

    def describe(self) -> dict:
        workers = self.client.scheduler_info().get("workers", {})
        return {"kind": self.kind, "scheduler": self.address, "workers": len(workers)}

    def interrupt(self, signum: int) -> None:
        super().interrupt(signum)
        sweeps = {t.get("sweep") for t in self._by_key.values()}
        try:
            for sweep in sweeps:
                self.client.run(interrupt_workers, int(signum), sweep)
        except Exception:  # a cluster that is going away: its points end with it
            for f in list(self._futures):
                f.cancel()

    def start(self, tasks, warm_tasks, timeout_s):
        self._spawn(self._stream, tasks, warm_tasks, timeout_s)

    def _stream(self, tasks, warm_tasks, timeout_s) -> None:
        given: set[str] = set()
        try:
            self._run_all(tasks, warm_tasks, timeout_s, given)
        except Exception as exc:  # the cluster failed (e.g. went away): every point left says so
            for t in tasks:
                if t["point"] not in given:
                    err = f"the Dask cluster failed before the point finished ({type(exc).__name__}: {exc})"
                    self._done.put((t, {"summary": None, "stop_reason": "cluster_failed", "error": err}))

    def _run_all(self, tasks, warm_tasks, timeout_s, given: set[str]) -> None:
        from distributed import as_completed

        workers = list(self.client.scheduler_info().get("workers", {}))
        for addr in workers:  # one at a time: never two processes compiling into one cache
            for w in warm_tasks:
                if self._signum is not None:
                    return
                f = self.client.submit(
                    run_on_worker, w, None, workers=[addr], allow_other_workers=False, pure=False
                )
                f.result()
        by_key = self._by_key
        for t in tasks:
            if self._signum is not None:
                break
            key = f"snakectl-{t['point']}-{t['nonce']}"
            f = self.client.submit(run_on_worker, t, timeout_s, pure=False, key=key)
            by_key[f.key] = t
            self._futures.append(f)
        for f in as_completed(list(self._futures), loop=self.client.loop):
            task = by_key[f.key]
            if f.cancelled():
                reason = "terminated" if self._signum == signal.SIGTERM else "interrupted"
                reply = {
                    "summary": None,
                    "stop_reason": reason,
                    "error": "cancelled with the study before it finished",
                }
            else:
                try:
                    reply = f.result()
                except Exception as exc:  # e.g. KilledWorker: the Dask worker died with the point
                    reply = {
                        "summary": None,
                        "stop_reason": "worker_died",
                        "error": f"{type(exc).__name__}: {exc}",
                    }
            given.add(task["point"])
            if not reply.get("not_started"):
                self._done.put((task, reply))

    def close(self) -> None:
        super().close()
        self.client.close()


__all__ = ["SECURITY_KEYS", "DaskExecutor", "interrupt_workers", "load_security", "run_on_worker"]
