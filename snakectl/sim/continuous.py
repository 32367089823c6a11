"""The continuous-time closed loop on the exact kinematic model: the paper's own setting.

Theorem 1 is a statement about the continuous-time feedback. A controller that offers a
:class:`~snakectl.control.base.ContinuousForm` gives the closed loop as one ODE on
``x = (g, phi, controller state)``; this module integrates it by classical RK4 with the
controller evaluated at each stage (the reference is sampled at the stage times), followed by
the controller's projection of its state back onto its manifold (a projection method keeps
RK4's order). Unlike the zero-order-hold loop of :mod:`snakectl.sim.zoh`, whose command is
frozen over a period, this reproduces the continuous-time decay rates k_g and k_eta to the
integrator's accuracy.
"""

from __future__ import annotations

import time

import numpy as np
from numba import types

from snakectl.control.base import CMD, CONTINUOUS_PROJECT, CONTINUOUS_RHS, ContinuousForm
from snakectl.core import signals as stop_signals
from snakectl.core.stop import Status, StopReason
from snakectl.kinematics.snake import det_A_phi, near_singular
from snakectl.lie.jit import jit_signature
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE
from snakectl.plants.kinematic import DET_FLOOR
from snakectl.reference.table import Reference
from snakectl.sim.instant import ON_SAMPLE
from snakectl.sim.record import CHUNK, Recorder
from snakectl.sim.result import RunResult
from snakectl.sim.stop import Stop, StopSpec, interrupted_stop

#: Steps per call of the compiled kernel (the loop returns to Python between calls for the
#: progress bar and Ctrl-C).
_KERNEL_STEPS = 2000
#: Where the plant's part sits in the closed-loop state x = (g, phi, controller state).
_X_G, _X_PHI, _X_CTRL = 0, 3, 5


_VEC = types.float64[::1]
_MAT = types.float64[:, ::1]
#: (rhs, project, params, rate_slots, rate_base): the controller's closed loop.
_LAW = types.Tuple(
    (
        types.FunctionType(CONTINUOUS_RHS),
        types.FunctionType(CONTINUOUS_PROJECT),
        _VEC,
        types.int64[::1],
        _VEC,
    )
)
#: (g_r, v_r, eta_r, eta_r_dot, ratio) on one grid.
_GRID = types.Tuple((_MAT, _MAT, _MAT, _MAT, _VEC))
#: (dt s, margin rad, n_hold).
_SCALARS = types.Tuple((types.float64, types.float64, types.int64))
_CHUNK_SIGNATURE = types.UniTuple(types.int64, 2)(
    _LAW, _VEC, types.int64, types.int64, _GRID, _GRID, types.UniTuple(_MAT, 2), _SCALARS
)


@jit_signature(types.void(_VEC, types.int64[::1], _VEC, types.float64))
def _set_rates(cp, slots, base, ratio):
    """The law's rate entries at a stage: cp[slots] = base / ratio."""
    for i in range(slots.size):
        cp[slots[i]] = base[i] / ratio


@jit_signature(_CHUNK_SIGNATURE)
def _run_chunk(law, X, k0, k1, half, left, out_arrays, sc):
    """RK4 steps k0 .. k1-1 of a chunk (indices local to it); returns (samples fully recorded
    so far, :class:`~snakectl.core.stop.Status`).

    ``half``: the reference (g_r, v_r, eta_r, eta_r_dot, ratio) on the chunk's half-step grid
    (index 2k = t_k, right limits); ``left``: at the ends of its steps as left limits (index k =
    t_{k+1}), for the last stage of each step. Step k is taken while ``k + 1 < n_hold`` (no step
    after the run's last instant); every stage sets the law's rate entries
    ``params[slots] = base / ratio`` of its time. ``out_arrays``: (state_out, ctrl_out).
    """
    rhs, project, cp, slots, base = law
    G, V, E, ED, RH = half
    GL, VL, EL, EDL, RL = left
    state_out, ctrl_out = out_arrays
    dt, margin, n_hold = sc
    nx = X.shape[0]
    out = np.empty(ctrl_out.shape[1])
    tmp = np.empty(ctrl_out.shape[1])
    k1v = np.empty(nx)
    k2v = np.empty(nx)
    k3v = np.empty(nx)
    k4v = np.empty(nx)
    Xs = np.empty(nx)
    for k in range(k0, k1):
        state_out[k, M_G : M_G + 3] = X[_X_G : _X_G + 3]
        state_out[k, M_PHI : M_PHI + 2] = X[_X_PHI : _X_PHI + 2]
        if near_singular(X[_X_PHI], X[_X_PHI + 1], margin):
            state_out[k, M_PHI_DOT : M_PHI_DOT + 2] = np.nan
            return k + 1, Status.NEAR_SINGULAR
        j = 2 * k
        _set_rates(cp, slots, base, RH[j])
        rhs(X, G[j], V[j], E[j], ED[j], cp, out, k1v)
        state_out[k, M_PHI_DOT] = out[CMD]
        state_out[k, M_PHI_DOT + 1] = out[CMD + 1]
        ctrl_out[k, :] = out
        if not np.all(np.isfinite(out)):
            return k + 1, Status.NON_FINITE_COMMAND
        if k + 1 >= n_hold:
            return k + 1, Status.OK
        Xs[:] = X + 0.5 * dt * k1v
        _set_rates(cp, slots, base, RH[j + 1])
        rhs(Xs, G[j + 1], V[j + 1], E[j + 1], ED[j + 1], cp, tmp, k2v)
        Xs[:] = X + 0.5 * dt * k2v
        rhs(Xs, G[j + 1], V[j + 1], E[j + 1], ED[j + 1], cp, tmp, k3v)
        Xs[:] = X + dt * k3v
        if abs(det_A_phi(Xs[_X_PHI : _X_PHI + 2])) < DET_FLOOR:
            return k + 1, Status.SINGULAR_IN_HOLD
        _set_rates(cp, slots, base, RL[k])
        rhs(Xs, GL[k], VL[k], EL[k], EDL[k], cp, tmp, k4v)
        X[:] = X + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        project(X)
        if not np.all(np.isfinite(X)):
            return k + 1, Status.NON_FINITE_STATE
    return k1, Status.OK


def _ratio(samples) -> np.ndarray:
    """The samples' slow-down ratio (ones when the clock is uniform)."""
    return np.ones(samples.t.size) if samples.ratio is None else np.ascontiguousarray(samples.ratio)


def run_continuous(
    reference: Reference,
    form: ContinuousForm,
    signals,
    g0,
    phi0,
    dt: float,
    n_steps: int,
    stop: StopSpec | None = None,
    progress=None,
    record_stride: int = 1,
    on_chunk=None,
) -> RunResult:
    """Integrate the continuous-time closed loop with RK4 at step dt.

    Parameters
    ----------
    reference : Reference
    form : ContinuousForm
        The controller's closed loop (``controller.continuous()`` after ``reset``).
    signals : Signals
        The controller's output layout.
    g0 : array_like, shape (3,)
        Initial pose of R_c (m, m, rad).
    phi0 : array_like, shape (2,)
        Initial joint angles, rad.
    dt : float
        Integration step, s.
    n_steps : int
        Number of samples (t = 0 .. (n_steps - 1) dt).
    stop : StopSpec, optional
    progress : callable, optional
        ``progress(k, n)`` after each chunk.
    record_stride : int
        Keep every ``record_stride``-th sample, and the last (1: all of them).
    on_chunk : callable, optional
        ``on_chunk(k0, chunk)`` with every chunk at the full rate (:mod:`snakectl.sim.record`).

    Returns
    -------
    RunResult
        ``state[:, phi_dot]`` holds the instantaneous joint rate A_phi(phi) v; ``controller_ns``
        holds, per sample, the chunk's wall time divided by its four law evaluations per step.
        The sample at which a stop was detected is included.
    """
    stop = StopSpec() if stop is None else stop
    half = reference.stream()
    left = reference.stream(limit="left")
    X = np.concatenate([np.asarray(g0, float), np.asarray(phi0, float), form.state])
    law = (form.rhs, form.project, form.params, form.rate_slots, form.rate_base)
    recorder = Recorder(record_stride, n_steps)
    margin = stop.singular_margin
    why = None
    k0 = 0
    wall = 0.0
    heard = len(stop_signals.received())
    try:
        while k0 < n_steps and why is None:
            k1 = min(n_steps, k0 + CHUNK)
            m = k1 - k0
            final = k1 == n_steps
            rh = half.sample(np.arange(2 * k0, min(2 * k1, 2 * n_steps - 1)) * (0.5 * dt))
            G, V, E, ED = (np.ascontiguousarray(a) for a in (rh.g_r, rh.v_r, rh.eta_r, rh.eta_r_dot))
            RH = _ratio(rh)
            t_left = np.arange(k0 + 1, min(k1 + 1, n_steps)) * dt
            if t_left.size:
                rl = left.sample(t_left)
                GL, VL, EL, EDL = (np.ascontiguousarray(a) for a in (rl.g_r, rl.v_r, rl.eta_r, rl.eta_r_dot))
                RL = _ratio(rl)
            else:  # a one-sample run takes no step
                GL, VL, EL, EDL = np.empty((0, 3)), np.empty((0, 3)), np.empty((0, 2)), np.empty((0, 2))
                RL = np.empty(0)
            state = np.full((m, STATE_SIZE), np.nan)
            ctrl = np.full((m, signals.size), np.nan)
            tns = np.zeros(m, dtype=np.int64)
            sc = (float(dt), float(margin), m if final else m + 1)
            wall0 = time.perf_counter()
            k = 0
            code = Status.OK
            try:
                while k < m:
                    kc = min(m, k + _KERNEL_STEPS)
                    c0 = time.perf_counter_ns()
                    k_new, code = _run_chunk(
                        law, X, k, kc, (G, V, E, ED, RH), (GL, VL, EL, EDL, RL), (state, ctrl), sc
                    )
                    tns[k:k_new] = int((time.perf_counter_ns() - c0) / max(1, 4 * (k_new - k)))
                    k = k_new
                    if progress is not None:
                        progress(k0 + k, n_steps)
                    stop_signals.raise_if_received(heard)
                    if code != Status.OK or k < kc:
                        break
            except KeyboardInterrupt:
                why = interrupted_stop((k0 + k) * dt)
            except Exception:
                if not stop_signals.arrived_since(heard):
                    raise
                why = interrupted_stop((k0 + k) * dt)  # the signal's exception, rewrapped on the way
            wall += time.perf_counter() - wall0
            t_stop = (k0 + k) * dt
            if code in ON_SAMPLE:
                t_stop = (k0 + k - 1) * dt  # the sample the stop was found on, kept
            if code in (Status.NEAR_SINGULAR, Status.SINGULAR_IN_HOLD):
                why = Stop(
                    StopReason.NEAR_SINGULAR_SHAPE,
                    f"the shape came within {margin} rad of a singularity at t = {t_stop:.4f} s",
                )
            elif code in (Status.NON_FINITE_COMMAND, Status.NON_FINITE_STATE):
                why = Stop(StopReason.NON_FINITE, f"the closed loop became non-finite at t = {t_stop:.4f} s")
            with stop_signals.atomic():  # the sinks fold a chunk whole, or a signal waits for them
                if k > 0:
                    chunk = RunResult.from_buffers(
                        rh.take(slice(0, None, 2)), state, ctrl, signals, tns, k, why, wall
                    )
                    recorder(k0, chunk)
                    if on_chunk is not None:
                        on_chunk(k0, chunk)
                k0 += k
    except KeyboardInterrupt:  # between chunks
        why = interrupted_stop(max(0, k0 - 1) * dt)
    return recorder.result(why, wall)  # re-raises the interrupt if it came before any sample


__all__ = ["run_continuous"]
