"""What a run keeps of its control samples, chunk by chunk: memory bounded by what is recorded.

The loops run a long run in chunks of :data:`CHUNK` control instants and hand each chunk, at
the full control rate, to the run's sinks (``on_chunk(k0, chunk)``, with k0 the chunk's first
instant): the :class:`Recorder` keeps every ``stride``-th sample and the last one, and the
analysis layer's reducers (:class:`snakectl.analysis.metrics.OnlineMetrics`) fold every sample
into the summary's metrics. A run of any length then holds one chunk at the control rate plus
the samples it records.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from snakectl.core.stop import Stop, StopReason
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


__all__ = ["CHUNK", "Recorder"]
