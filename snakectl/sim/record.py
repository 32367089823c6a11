"""What a run keeps of its control samples, chunk by chunk: memory bounded by what is recorded.

The loops run a long run in chunks of :data:`CHUNK` control instants and hand each chunk, at
the full control rate, to the run's sinks (``on_chunk(k0, chunk)``, with k0 the chunk's first
instant): the :class:`Recorder` keeps every ``stride``-th sample and the last one, and the
analysis layer's reducers (:class:`snakectl.analysis.metrics.OnlineMetrics`) fold every sample
into the summary's metrics. A run of any length then holds one chunk at the control rate plus
the samples it records.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from snakectl.core import signals
from snakectl.core.stop import Stop, StopReason, interrupted_stop
from snakectl.sim.result import RunResult

#: Control instants per chunk (about 0.4 kB each at the control rate: some 7 MB a chunk).
CHUNK = 16384


class Recorder:
    """Keeps the control samples ``k = 0, stride, 2 stride, ...`` of a run and its last sample,
    in arrays allocated once at their final size (no copy when the run ends).

    Parameters
    ----------
    stride : int
        Keep one control instant in ``stride`` (1: every one).
    n_steps : int
        The run's control instants.
    """

    def __init__(self, stride: int, n_steps: int):
        if stride < 1:
            raise ValueError(f"stride must be >= 1, got {stride}")
        self.stride = int(stride)
        self.capacity = -(-int(n_steps) // self.stride) + 1
        self._buffers: RunResult | None = None
        self._kept = 0
        self._last: RunResult | None = None
        self._last_kept = False
        self.samples = 0  # control instants seen

    def __call__(self, k0: int, chunk: RunResult) -> None:
        m = chunk.t.size
        if m == 0:
            return
        first = (-k0) % self.stride  # the first instant of the chunk that is a multiple of stride
        idx = np.arange(first, m, self.stride)
        if idx.size:
            self._store(chunk, idx)
        self._last = chunk.take(np.array([m - 1]))  # an index array: a copy of the loop's buffer
        self._last_kept = bool(idx.size) and idx[-1] == m - 1
        self.samples = k0 + m

    def _store(self, chunk: RunResult, idx: np.ndarray) -> None:
        if self._buffers is None:
            self._buffers = _allocate(chunk, self.capacity)
        b, a = self._buffers, self._kept
        z = a + idx.size
        b.t[a:z] = chunk.t[idx]
        b.state[a:z] = chunk.state[idx]
        b.ctrl[a:z] = chunk.ctrl[idx]
        b.controller_ns[a:z] = chunk.controller_ns[idx]
        for f in chunk.ref.__dataclass_fields__:
            if getattr(b.ref, f) is not None:  # ratio: None on a uniform clock
                getattr(b.ref, f)[a:z] = getattr(chunk.ref, f)[idx]
        for name, v in (chunk.perturbed or {}).items():
            b.perturbed[name][a:z] = v[idx]
        self._kept = z

    def result(self, stop: Stop | None, wall_s: float) -> RunResult:
        """The kept samples (the run's last sample always among them), ended by ``stop``.

        Raises
        ------
        KeyboardInterrupt
            If a signal stopped the run before its first control step: there is no run.
        """
        if self._last is None:
            if stop is not None and stop.reason == StopReason.INTERRUPTED:
                raise KeyboardInterrupt(stop.message)
            raise ValueError("the run recorded no sample")
        if not self._last_kept:
            self._store(self._last, np.array([0]))
        return replace(
            self._buffers.take(slice(0, self._kept)),
            completed=stop is None,
            stop_reason=None if stop is None else stop.reason,
            stop_message=None if stop is None else stop.message,
            wall_s=wall_s,
        )


def _allocate(like: RunResult, n: int) -> RunResult:
    """Empty arrays for n samples shaped as those of ``like``."""

    def new(a):
        return None if a is None else np.empty((n, *a.shape[1:]), dtype=a.dtype)

    ref = like.ref
    return RunResult(
        t=new(like.t),
        state=new(like.state),
        ctrl=new(like.ctrl),
        signals=like.signals,
        ref=type(ref)(**{f: new(getattr(ref, f)) for f in ref.__dataclass_fields__}),
        controller_ns=new(like.controller_ns),
        completed=True,
        stop_reason=None,
        stop_message=None,
        wall_s=0.0,
        perturbed=None if like.perturbed is None else {k: new(v) for k, v in like.perturbed.items()},
    )


#: ``prepare(k0, k1) -> chunk``: what a loop's chunk of instants k0 .. k1-1 needs, made before the
#: chunk is timed (its reference samples, its buffers, its records).
ChunkPreparer = Callable[[int, int], object]
#: ``run(chunk) -> (m, stop, build)``: the chunk run, m instants of it recorded, the stop it found
#: or None, and ``build(wall_s)``, the chunk's RunResult.
ChunkRunner = Callable[[object], tuple[int, "Stop | None", Callable[[float], RunResult]]]


def drive_chunks(
    n: int, dt: float, prepare: ChunkPreparer, run: ChunkRunner, record_stride: int = 1, on_chunk=None
) -> RunResult:
    """Run a loop chunk by chunk and keep what it records: the chunk driver of the zero-order-hold
    and continuous-time loops and of an environment's recorded episode.

    Parameters
    ----------
    n : int
        The run's control instants.
    dt : float
        Control period (or step), s: where an interrupt between chunks stopped the run.
    prepare : callable
        :data:`ChunkPreparer`: the set-up of a chunk of at most :data:`CHUNK` instants.
    run : callable
        :data:`ChunkRunner`: the loop over that chunk, the part the run's wall time counts.
    record_stride : int
        Keep every ``record_stride``-th sample and the last.
    on_chunk : callable, optional
        ``on_chunk(k0, chunk)`` with each chunk at the full rate, in order.

    Returns
    -------
    RunResult
        The kept samples up to the first stop; its ``wall_s`` is the loop's own time, s (the
        chunks' runs, not their set-up nor the sinks). The sinks receive a chunk whole or not at
        all: a signal that arrives while they fold it waits for them.
    """
    recorder = Recorder(record_stride, n)
    why = None
    k0 = 0
    wall = 0.0
    try:
        while k0 < n and why is None:
            chunk_in = prepare(k0, min(n, k0 + CHUNK))
            wall0 = time.perf_counter()
            m, why, build = run(chunk_in)
            wall += time.perf_counter() - wall0
            with signals.atomic():
                if m > 0:
                    chunk = build(wall)
                    recorder(k0, chunk)
                    if on_chunk is not None:
                        on_chunk(k0, chunk)
                k0 += m
    except KeyboardInterrupt:  # between chunks
        why = interrupted_stop(max(0, k0 - 1) * dt)
    return recorder.result(why, wall)  # re-raises the interrupt if it came before any sample


__all__ = ["CHUNK", "ChunkPreparer", "ChunkRunner", "Recorder", "drive_chunks"]
