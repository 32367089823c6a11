"""The zero-order-hold loop: a fixed control rate, the command held over each period, stops.

At every control instant ``t_k = k dt`` the loop reads the plant, hands the controller the
observation and the reference sampled at t_k, and holds the returned joint-rate command for
dt. The run goes in chunks of :data:`~snakectl.sim.record.CHUNK` instants: each is handed at
the full control rate to the sinks (the metrics see every sample) and only the recorded samples
are kept, so memory is bounded by what is recorded, not by the duration.

With a perturbation :class:`~snakectl.sim.channel.Channel`, the controller reads the channel's
measurement and the plant holds the channel's applied command; the true measurement, what the
controller read, the applied command and the true state's tracking error are all kept.

An instant's rules are :func:`snakectl.sim.instant.control_instant`. When the plant offers a
compiled hold loop (``run_compiled``: both plants do) and the controller a compiled form, the
chunk runs in one kernel, the channel inside it, and returns here every few thousand instants
for the progress bar and Ctrl-C. A controller without a compiled form runs in the Python loop
below: the reference the compiled loops are held to (``tests/test_loop.py``), with the same
channel stages called from Python.
"""

from __future__ import annotations

import math
import time

import numpy as np

from snakectl.control.base import CMD, Controller, Observation
from snakectl.control.loop import RECORD_PERTURBED, RECORD_Z_TRUE, identity_side
from snakectl.core import signals
from snakectl.core.stop import Status, near_singular_stop
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE, Plant, PlantError
from snakectl.reference.table import Reference, ReferenceSamples
from snakectl.sim.channel import Channel
from snakectl.sim.instant import ON_SAMPLE, control_instant
from snakectl.sim.record import CHUNK, drive_chunks
from snakectl.sim.result import RunResult
from snakectl.sim.stop import Stop, StopSpec, interrupted_stop, non_finite_stop, shape_stop


def initial_observation(
    plant: Plant, reference: Reference, channel: Channel | None = None
) -> tuple[Observation, np.ndarray]:
    """The observation at t = 0 of a reset plant (a MuJoCo snake has settled on its wheels and
    may have moved a little), and the raw measurement; through ``channel`` (started here) if
    given, the observation is what the controller's sensors read."""
    meas = np.empty(STATE_SIZE)
    plant.observe(meas)
    seen = meas if channel is None else channel.start(meas)
    r0 = reference.sample(np.zeros(1))
    obs = Observation(
        0.0,
        seen[M_G : M_G + 3].copy(),
        seen[M_PHI : M_PHI + 2].copy(),
        seen[M_PHI_DOT : M_PHI_DOT + 2].copy(),
        r0.g_r[0],
        r0.v_r[0],
        r0.eta_r[0],
        r0.eta_r_dot[0],
    )
    return obs, meas


def run_zoh(
    plant: Plant,
    controller: Controller,
    ref: ReferenceSamples | Reference,
    dt: float,
    n_steps: int | None = None,
    stop: StopSpec | None = None,
    progress=None,
    compiled: bool = True,
    record_stride: int = 1,
    on_chunk=None,
    channel: Channel | None = None,
) -> RunResult:
    """Run the closed loop on the time grid ``t_k = k dt`` under a zero-order hold.

    Parameters
    ----------
    plant : Plant
        Already reset to the initial state.
    controller : Controller
        Already reset (:meth:`~snakectl.control.base.Controller.reset`).
    ref : ReferenceSamples or Reference
        The reference on ``t_k = k dt`` (its samples set the run's length), or the reference
        itself, sampled chunk by chunk (then ``n_steps`` is required).
    dt : float
        Control period, s.
    n_steps : int, optional
        Control instants (default: the samples of ``ref``).
    stop : StopSpec, optional
    progress : callable, optional
        Called as ``progress(k, n)`` about a hundred times per run.
    compiled : bool
        Use the plant's compiled loop when both plant and controller offer one.
    record_stride : int
        Keep every ``record_stride``-th control sample, and the last (1: all of them).
    on_chunk : callable, optional
        ``on_chunk(k0, chunk)`` with every chunk of the run at the full control rate
        (:mod:`snakectl.sim.record`), in order.
    channel : Channel, optional
        Sensors, delays and actuator limits between plant and controller, already started
        (:meth:`~snakectl.sim.channel.Channel.start`); None: the controller reads the plant and
        drives it directly.

    Returns
    -------
    RunResult
        The kept samples up to where the run ended, the sample at which a stop was detected
        included. A KeyboardInterrupt stops the loop and is reported as ``stop_reason =
        "interrupted"``.
    """
    stop = StopSpec() if stop is None else stop
    n, chunk_of = _chunk_source(ref, n_steps, dt)
    kernel = controller.compiled() if compiled and hasattr(plant, "run_compiled") else None
    loop = (
        None
        if kernel is None
        else CompiledLoop(kernel, channel, controller.signals, dt, stop.singular_margin)
    )
    width = controller.signals.size
    every = max(1, n // 100)

    def prepare(k0, k1):
        return k0, k1, chunk_of(k0, k1)

    def run(chunk):
        # the records (the channel's draws among them) are made here, in the loop's time
        k0, k1, cref = chunk
        tns = np.zeros(k1 - k0, dtype=np.int64)
        if loop is not None:
            record, state, ctrl, pert = loop.chunk(cref, k0, k1 == n)
            m, why = run_chunk(plant, record, tns, k0, n, progress)
        else:
            state = np.full((k1 - k0, STATE_SIZE), np.nan)
            ctrl = np.full((k1 - k0, width), np.nan)
            pert = None if channel is None else _perturbed_buffers(k1 - k0, controller)
            bufs = (state, ctrl, tns, pert)
            m, why = _run_python(
                plant, controller, cref, dt, stop, bufs, (k0, n, k1 == n), progress, every, channel
            )
        return (
            m,
            why,
            lambda wall: RunResult.from_buffers(
                cref, state, ctrl, controller.signals, tns, m, why, wall, perturbed=pert
            ),
        )

    return drive_chunks(n, dt, prepare, run, record_stride, on_chunk)


def _chunk_source(ref, n_steps, dt):
    """The run's instants and ``chunk_of(k0, k1)``, the reference on instants k0 .. k1-1."""
    if isinstance(ref, ReferenceSamples):
        n = ref.t.size if n_steps is None else min(n_steps, ref.t.size)
        return n, lambda k0, k1: ref.take(slice(k0, k1))
    if n_steps is None:
        raise ValueError("n_steps is required with a Reference")
    stream = ref.stream()
    return n_steps, lambda k0, k1: reference_chunk(stream, k0, n_steps, dt)[1]


def reference_chunk(stream, k: int, n: int, dt: float) -> tuple[int, ReferenceSamples]:
    """The reference on the chunk of control instants that holds instant k, sampled as the loop
    samples it: ``(k0, samples)`` for the instants ``k0 .. min(n, k0 + CHUNK) - 1``, ``k0`` the
    multiple of ``CHUNK`` at or below k (another loop over the same instants, an environment's,
    gets the same numbers from it).

    Parameters
    ----------
    stream : the reference's ``stream()``
    k, n : int
        The instant and the run's number of instants.
    dt : float
        Control period, s.
    """
    k0 = (k // CHUNK) * CHUNK
    return k0, stream.sample(np.arange(k0, min(n, k0 + CHUNK)) * dt)


class CompiledLoop:
    """The ``LOOP`` record (:mod:`snakectl.control.loop`) of one run, made chunk by chunk.

    Parameters
    ----------
    kernel : CompiledController
    channel : Channel or None
        Started (:meth:`~snakectl.sim.channel.Channel.start`); None: the identity.
    signals : Signals
        The controller's output layout.
    dt : float
        Control period, s.
    margin : float
        ``stop.singular_margin``, rad.

    Attributes
    ----------
    work : tuple of ndarray
        The ``WORK`` buffers, the same for every chunk (the last instant's joint rates carry over).
    """

    def __init__(self, kernel, channel: Channel | None, signals, dt: float, margin: float):
        self.law = kernel.law()
        self.channel = channel
        self.signals = signals
        self.dt, self.margin = float(dt), float(margin)
        self.work = (
            np.empty(STATE_SIZE),
            np.empty(STATE_SIZE),
            np.empty(signals.size),
            np.zeros(2),
            np.empty(5),
        )
        self.flags = 0
        if channel is not None:
            self.flags |= RECORD_PERTURBED
            if "z" in signals:
                self.flags |= RECORD_Z_TRUE
        self._null = (identity_side(), identity_side())

    def chunk(self, ref: ReferenceSamples, k0: int, final: bool):
        """The record of the chunk of instants k0 .. k0 + m - 1 (m the samples of ``ref``) and its
        output buffers: ``(record, state, ctrl, perturbed)``, the last a dict or None."""
        m = ref.t.size
        ratio = np.ones(m) if ref.ratio is None else ref.ratio
        r = tuple(
            np.ascontiguousarray(a, dtype=float)
            for a in (ref.t, ref.g_r, ref.v_r, ref.eta_r, ref.eta_r_dot, ratio)
        )
        state = np.full((m, STATE_SIZE), np.nan)
        ctrl = np.full((m, self.signals.size), np.nan)
        rows = m if self.flags & RECORD_PERTURBED else 0
        measured = np.full((rows, STATE_SIZE), np.nan)
        applied = np.full((rows, 2), np.nan)
        z_true = np.full((m if self.flags & RECORD_Z_TRUE else 0, 5), np.nan)
        chan = self._null if self.channel is None else self.channel.records(k0, m)
        sc = (self.dt, self.margin, m if final else m + 1, int(k0), self.flags)
        record = (self.law, r, chan, (state, ctrl, measured, applied, z_true), self.work, sc)
        pert = None
        if self.flags & RECORD_PERTURBED:
            pert = {"measured": measured, "applied": applied}
            if "z" in self.signals:
                pert["z_true"] = z_true
        return record, state, ctrl, pert


def _perturbed_buffers(m: int, controller) -> dict:
    """The chunk buffers of a perturbed run (:attr:`RunResult.perturbed`)."""
    out = {"measured": np.full((m, STATE_SIZE), np.nan), "applied": np.full((m, 2), np.nan)}
    if "z" in controller.signals:
        out["z_true"] = np.full((m, 5), np.nan)
    return out


def _run_python(plant, controller, ref, dt, stop, buffers, where, progress, every, channel=None):
    """The instants of one chunk; returns (samples recorded, stop or None). ``buffers``: (state,
    ctrl, tns, perturbed or None), written; ``where``: (the chunk's first instant, the run's
    instants, whether the chunk ends the run)."""
    state, ctrl, tns, pert = buffers
    k0, n, final = where
    m = ref.t.size
    meas = np.empty(STATE_SIZE)
    seen = meas if channel is None else np.empty(STATE_SIZE)  # what the controller reads
    g, phi, phi_dot = seen[M_G : M_G + 3], seen[M_PHI : M_PHI + 2], seen[M_PHI_DOT : M_PHI_DOT + 2]
    true_phi = meas[M_PHI : M_PHI + 2]
    u = np.empty(2)
    heard = len(signals.received())
    if pert is not None:
        measured, applied, z_true = pert["measured"], pert["applied"], pert.get("z_true")
    t, g_r, v_r, eta_r, eta_r_dot = ref.t, ref.g_r, ref.v_r, ref.eta_r, ref.eta_r_dot
    ratio = ref.ratio  # a varying slow-down: the gains of each instant (compiled loops: rate_slots)
    margin = stop.singular_margin
    hold_until = m - 1 if final else m  # no hold after the run's last instant
    why = None
    k = 0
    perf = time.perf_counter_ns
    try:
        for k in range(m):
            plant.observe(meas)
            state[k] = meas
            why = shape_stop(true_phi, margin, float(t[k]))
            if why is not None:
                break
            if channel is not None:
                channel.measure(meas, seen)
                measured[k] = seen
                if z_true is not None:  # before the command moves the controller's state on
                    true_obs = Observation(
                        float(t[k]),
                        meas[M_G : M_G + 3],
                        true_phi,
                        meas[M_PHI_DOT : M_PHI_DOT + 2],
                        g_r[k],
                        v_r[k],
                        eta_r[k],
                        eta_r_dot[k],
                    )
                    e = controller.error(true_obs)
                    z_true[k] = np.nan if e is None else e
            obs = Observation(float(t[k]), g, phi, phi_dot, g_r[k], v_r[k], eta_r[k], eta_r_dot[k])
            if ratio is not None:
                controller.rescale_time(float(ratio[k]))
            t0 = perf()
            out = controller.command(obs, dt)
            tns[k] = perf() - t0
            ctrl[k] = out
            if not (math.isfinite(out[CMD]) and math.isfinite(out[CMD + 1])):
                why = non_finite_stop(float(t[k]))
                break
            if channel is None:
                u = out[CMD : CMD + 2]
            else:
                channel.actuate(out[CMD : CMD + 2], u)
                applied[k] = u
            if k < hold_until:
                plant.step(u, dt)
            if (k0 + k) % every == 0:
                if progress is not None:
                    progress(k0 + k, n)
                signals.raise_if_received(heard)
        else:
            return m, None
    except PlantError as exc:
        return k + 1, Stop(exc.reason, str(exc))
    except KeyboardInterrupt:
        return k, interrupted_stop(float(t[k]))
    except Exception:
        if not signals.arrived_since(heard):
            raise
        return k, interrupted_stop(float(t[k]))  # the signal's exception, rewrapped on the way
    return k + 1, why  # the stopping sample is kept


def run_chunk(plant, record, tns, k0: int = 0, n: int = 0, progress=None):
    """The instants of one chunk in the plant's compiled loop (``plant.run_compiled``), from its
    first row to its last or to a stop.

    Parameters
    ----------
    plant : Plant
        One with ``run_compiled``.
    record : tuple
        The chunk's ``LOOP`` record (:meth:`CompiledLoop.chunk`).
    tns : ndarray of int64, shape (m,)
        Written: per instant, the kernel's wall time over its instants, ns.
    k0, n : int
        The chunk's first instant and the run's instants, for ``progress(k, n)``.

    Returns
    -------
    (samples recorded, Stop or None)
    """
    m = tns.size
    j = 0
    why = None
    heard = len(signals.received())
    t = record[1][0]
    try:
        while j < m:
            c0 = time.perf_counter_ns()
            j_new, code, why = plant.run_compiled(control_instant, record, j, m)
            tns[j:j_new] = (time.perf_counter_ns() - c0) // max(1, j_new - j)
            j = j_new
            if why is None and code in ON_SAMPLE:
                why = _sample_stop(code, record, j - 1)
            if why is not None:
                break
            if progress is not None:
                progress(k0 + j, n)
            signals.raise_if_received(heard)
    except KeyboardInterrupt:
        return j, interrupted_stop(float(t[min(j, m - 1)]))
    except Exception:
        if not signals.arrived_since(heard):
            raise
        return j, interrupted_stop(float(t[min(j, m - 1)]))  # the signal's exception, rewrapped on the way
    return j, why


def _sample_stop(code: Status, record, j: int) -> Stop:
    """The stop a compiled instant found on its own sample j (its shape, its command)."""
    t = float(record[1][0][j])
    if code == Status.NEAR_SINGULAR:
        phi = record[3][0][j, M_PHI : M_PHI + 2]
        return near_singular_stop(float(phi[0]), float(phi[1]), record[5][1], t)
    return non_finite_stop(t)


__all__ = ["CompiledLoop", "initial_observation", "reference_chunk", "run_chunk", "run_zoh"]
