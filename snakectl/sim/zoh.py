"""The zero-order-hold loop: a fixed control rate, the command held over each period, stops.

At every control instant ``t_k = k dt`` the loop reads the plant, hands the controller the
observation and the reference sampled at t_k, and holds the returned joint-rate command for
dt. The run goes in chunks of :data:`~snakectl.sim.record.CHUNK` instants: each is handed at
the full control rate to the sinks (the metrics see every sample) and only the recorded samples
are kept, so memory is bounded by what is recorded, not by the duration.

With a perturbation :class:`~snakectl.sim.channel.Channel`, the controller reads the channel's
measurement and the plant holds the channel's applied command; the true measurement, what the
controller read, the applied command and the true state's tracking error are all kept. Such a
run always takes the Python loop.

When the plant offers a compiled loop (``run_compiled``) and the controller a compiled form,
the same loop runs in one kernel (:meth:`snakectl.plants.mujoco.plant.MujocoPlant.run_compiled`)
and returns here every few thousand instants for the progress bar and Ctrl-C; it gives the
numbers of the Python loop below (``tests/test_mujoco_loop.py``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from snakectl.control.base import CMD, Controller, Observation
from snakectl.core import signals
from snakectl.core.stop import StopReason
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE, Plant, PlantError
from snakectl.reference.table import Reference, ReferenceSamples
from snakectl.sim.channel import Channel
from snakectl.sim.record import CHUNK, Recorder
from snakectl.sim.result import RunResult
from snakectl.sim.stop import Stop, StopSpec, interrupted_stop, non_finite_stop, shape_stop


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
    if isinstance(ref, ReferenceSamples):
        n = ref.t.size if n_steps is None else min(n_steps, ref.t.size)
        samples = ref

        def chunk_of(k0, k1):
            return samples.take(slice(k0, k1))
    else:
        if n_steps is None:
            raise ValueError("n_steps is required with a Reference")
        n = n_steps
        stream = ref.stream()

        def chunk_of(k0, k1):
            return reference_chunk(stream, k0, n, dt)[1]

    use_kernel = compiled and channel is None and hasattr(plant, "run_compiled")
    kernel = controller.compiled() if use_kernel else None
    recorder = Recorder(record_stride, n)
    width = controller.signals.size
    why = None
    k0 = 0
    wall = 0.0
    every = max(1, n // 100)
    try:
        while k0 < n and why is None:
            k1 = min(n, k0 + CHUNK)
            cref = chunk_of(k0, k1)
            state = np.full((k1 - k0, STATE_SIZE), np.nan)
            ctrl = np.full((k1 - k0, width), np.nan)
            tns = np.zeros(k1 - k0, dtype=np.int64)
            pert = None if channel is None else _perturbed_buffers(k1 - k0, controller)
            final = k1 == n
            wall0 = time.perf_counter()
            if kernel is not None:
                m, why = _run_compiled(
                    plant, kernel, cref, dt, stop, state, ctrl, tns, final, k0, n, progress
                )
            else:
                m, why = _run_python(
                    plant,
                    controller,
                    cref,
                    dt,
                    stop,
                    state,
                    ctrl,
                    tns,
                    final,
                    k0,
                    n,
                    progress,
                    every,
                    channel,
                    pert,
                )
            wall += time.perf_counter() - wall0
            with signals.atomic():  # the sinks fold a chunk whole, or a signal waits for them
                if m > 0:
                    chunk = RunResult.from_buffers(
                        cref, state, ctrl, controller.signals, tns, m, why, wall, perturbed=pert
                    )
                    recorder(k0, chunk)
                    if on_chunk is not None:
                        on_chunk(k0, chunk)
                k0 += m
    except KeyboardInterrupt:  # between chunks
        why = interrupted_stop(max(0, k0 - 1) * dt)
    return recorder.result(why, wall)  # re-raises the interrupt if it came before any sample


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


#: Stops detected on the sample itself (its measurement or its command): that sample is kept.
_ON_SAMPLE = (StopReason.NEAR_SINGULAR_SHAPE, StopReason.NON_FINITE)


def _perturbed_buffers(m: int, controller) -> dict:
    """The chunk buffers of a perturbed run (:attr:`RunResult.perturbed`)."""
    out = {"measured": np.full((m, STATE_SIZE), np.nan), "applied": np.full((m, 2), np.nan)}
    if "z" in controller.signals:
        out["z_true"] = np.full((m, 5), np.nan)
    return out


def _run_python(
    plant, controller, ref, dt, stop, state, ctrl, tns, final, k0, n, progress, every, channel=None, pert=None
):
    """The instants of one chunk; returns (samples recorded, stop or None)."""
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
            if not math.isfinite(out[CMD] + out[CMD + 1]):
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


def _run_compiled(plant, kernel, ref, dt, stop, state, ctrl, tns, final, k0, n, progress):
    """The instants of one chunk in the plant's compiled loop; returns (samples, stop or None)."""
    m = ref.t.size
    k = 0
    why = None
    heard = len(signals.received())
    try:
        while k < m:
            c0 = time.perf_counter_ns()
            k_new, why = plant.run_compiled(kernel, ref, dt, stop.singular_margin, k, state, ctrl, final)
            tns[k:k_new] = (time.perf_counter_ns() - c0) // max(1, k_new - k)
            k = k_new
            if why is not None:
                break
            if progress is not None:
                progress(k0 + k, n)
            signals.raise_if_received(heard)
    except KeyboardInterrupt:
        return k, interrupted_stop(float(plant.time))
    except Exception:
        if not signals.arrived_since(heard):
            raise
        return k, interrupted_stop(float(plant.time))  # the signal's exception, rewrapped on the way
    if why is not None and why.reason in _ON_SAMPLE and k < m:
        return k + 1, why
    return k, why


__all__ = ["reference_chunk", "run_zoh"]
