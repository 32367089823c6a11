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
from snakectl.control.loop import ERROR, SIDE, identity_side, no_error
from snakectl.core import signals as stop_signals
from snakectl.core.stop import Status, StopReason
from snakectl.kinematics.snake import det_A_phi, near_singular
from snakectl.lie.jit import entry_point, jit, jit_signature
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE
from snakectl.plants.kinematic import DET_FLOOR, pose_rate
from snakectl.reference.table import Reference
from snakectl.sim.instant import ON_SAMPLE, apply_side
from snakectl.sim.record import drive_chunks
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
#: (dt s, margin rad, n_hold, k_base).
_SCALARS = types.Tuple((types.float64, types.float64, types.int64, types.int64))


@jit_signature(types.void(_VEC, types.int64[::1], _VEC, types.float64))
def _set_rates(cp, slots, base, ratio):
    """The law's rate entries at a stage: cp[slots] = base / ratio."""
    for i in range(slots.size):
        cp[slots[i]] = base[i] / ratio


#: (flag, sensing, actuation, geometry, error, (measured, applied, z_true), (meas, Xm, z)): what a
#: perturbed closed loop adds (flag 0: none, and the law's own model is the plant's; 1: the
#: plant's own kinematics, geometry (gamma* rad, L m); 2: a channel as well, recorded).
_PERTURBATION = types.Tuple(
    (
        types.int64,
        SIDE,
        SIDE,
        _VEC,
        types.FunctionType(ERROR),
        types.UniTuple(_MAT, 3),
        types.UniTuple(_VEC, 3),
    )
)
_CHUNK_SIGNATURE = types.UniTuple(types.int64, 2)(
    _LAW, _VEC, types.int64, types.int64, _GRID, _GRID, types.UniTuple(_MAT, 2), _SCALARS, _PERTURBATION
)


@jit
def _field(law, pert, X, grid, i, k, j, out, dX):
    """The closed loop's rate dX at X, the law's output in ``out``, at the stage of step k (chunk
    row j) whose reference and slow-down are row i of ``grid`` (g_r, v_r, eta_r, eta_r_dot, ratio).

    Unperturbed, it is the controller's own field (its model is the plant). Perturbed: the law
    reads the plant's (g, phi) through the channel's stateless sensing stages, with the draws of
    instant k held over the step (noise sampled at the control instants); its command passes the
    stateless actuation stages (a rate limit); the plant's part of dX is the true kinematics
    (9)-(10) of the plant's geometry under those joint rates, and the controller's part is the
    law's."""
    rhs, cp, slots, base = law[0], law[2], law[3], law[4]
    g_r, v_r, eta_r, eta_r_dot = grid[0][i], grid[1][i], grid[2][i], grid[3][i]
    _set_rates(cp, slots, base, grid[4][i])
    if pert[0] == 0:
        rhs(X, g_r, v_r, eta_r, eta_r_dot, cp, out, dX)
        return
    sensing, actuation, geo = pert[1], pert[2], pert[3]
    meas, Xm = pert[6][0], pert[6][1]
    meas[M_G : M_G + 3] = X[_X_G : _X_G + 3]
    meas[M_PHI : M_PHI + 2] = X[_X_PHI : _X_PHI + 2]
    meas[M_PHI_DOT : M_PHI_DOT + 2] = 0.0  # the continuous law reads no rate
    apply_side(sensing, k, j, meas)
    Xm[:] = X
    Xm[_X_G : _X_G + 3] = meas[M_G : M_G + 3]
    Xm[_X_PHI : _X_PHI + 2] = meas[M_PHI : M_PHI + 2]
    rhs(Xm, g_r, v_r, eta_r, eta_r_dot, cp, out, dX)
    u = meas[M_PHI_DOT : M_PHI_DOT + 2]  # as scratch: the applied joint rates
    u[0] = out[CMD]
    u[1] = out[CMD + 1]
    apply_side(actuation, k, j, u)
    vx, vy, vth = pose_rate(X[_X_G + 2], X[_X_PHI : _X_PHI + 2], u, geo[0], geo[1])
    dX[_X_G] = vx
    dX[_X_G + 1] = vy
    dX[_X_G + 2] = vth
    dX[_X_PHI] = u[0]
    dX[_X_PHI + 1] = u[1]


@jit
def _record_perturbed(law, pert, X, g_r, eta_r, k, j, out):
    """At a sample: what the law read, the joint rates applied, and the true state's z."""
    measured, applied, z_true = pert[5]
    meas, z = pert[6][0], pert[6][2]
    measured[j, M_G : M_G + 3] = pert[6][1][_X_G : _X_G + 3]
    measured[j, M_PHI : M_PHI + 2] = pert[6][1][_X_PHI : _X_PHI + 2]
    measured[j, M_PHI_DOT : M_PHI_DOT + 2] = np.nan
    applied[j, :] = meas[M_PHI_DOT : M_PHI_DOT + 2]
    if z_true.shape[0]:
        meas[M_G : M_G + 3] = X[_X_G : _X_G + 3]
        meas[M_PHI : M_PHI + 2] = X[_X_PHI : _X_PHI + 2]
        pert[4](meas, g_r, eta_r, law[2], X[_X_CTRL:], out, z)
        z_true[j, :] = z


@jit_signature(_CHUNK_SIGNATURE)
def _run_chunk(law, X, k0, k1, half, left, out_arrays, sc, pert):
    """RK4 steps k0 .. k1-1 of a chunk (indices local to it); returns (samples fully recorded
    so far, :class:`~snakectl.core.stop.Status`).

    ``half``: the reference (g_r, v_r, eta_r, eta_r_dot, ratio) on the chunk's half-step grid
    (index 2k = t_k, right limits); ``left``: at the ends of its steps as left limits (index k =
    t_{k+1}), for the last stage of each step. Step k is taken while ``k + 1 < n_hold`` (no step
    after the run's last instant); every stage sets the law's rate entries of its time
    (:func:`_field`). ``out_arrays``: (state_out, ctrl_out); ``pert``: :data:`_PERTURBATION`,
    whose ``k_base`` is the run's instant of the chunk's row 0 (in ``sc``).
    """
    project = law[1]
    state_out, ctrl_out = out_arrays
    dt, margin, n_hold, k_base = sc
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
        g = k_base + k
        _field(law, pert, X, half, j, g, k, out, k1v)
        state_out[k, M_PHI_DOT] = k1v[_X_PHI]
        state_out[k, M_PHI_DOT + 1] = k1v[_X_PHI + 1]
        ctrl_out[k, :] = out
        if pert[0] == 2:
            _record_perturbed(law, pert, X, half[0][j], half[2][j], g, k, out)
        if not np.all(np.isfinite(out)):
            return k + 1, Status.NON_FINITE_COMMAND
        if k + 1 >= n_hold:
            return k + 1, Status.OK
        Xs[:] = X + 0.5 * dt * k1v
        _field(law, pert, Xs, half, j + 1, g, k, tmp, k2v)
        Xs[:] = X + 0.5 * dt * k2v
        _field(law, pert, Xs, half, j + 1, g, k, tmp, k3v)
        Xs[:] = X + dt * k3v
        if abs(det_A_phi(Xs[_X_PHI : _X_PHI + 2])) < DET_FLOOR:
            return k + 1, Status.SINGULAR_IN_HOLD
        _field(law, pert, Xs, left, k, g, k, tmp, k4v)
        X[:] = X + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        project(X)
        if not np.all(np.isfinite(X)):
            return k + 1, Status.NON_FINITE_STATE
    return k1, Status.OK


#: :func:`_run_chunk`'s compiled entry (:func:`~snakectl.lie.jit.entry_point`: no typing of its records).
_RUN_CHUNK = entry_point(_run_chunk)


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
    channel=None,
    plant_geometry: tuple[float, float] | None = None,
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
    channel : Channel, optional
        Started; only stateless stages (:func:`continuous_problem`): each acts at every RK4 stage
        with the draws of its step's control instant. Needs ``plant_geometry``.
    plant_geometry : (float, float), optional
        The plant's gamma* (rad) and L (m). With a channel, or when the controller's model of the
        snake (``form.geometry``) is another one (a model mismatch), the plant's part of the field
        is the plant's true kinematics under the applied joint rates; otherwise the controller's
        own field is integrated, the plant being the model it holds.

    Returns
    -------
    RunResult
        ``state[:, phi_dot]`` holds the instantaneous joint rate (the applied one, perturbed);
        ``controller_ns`` holds, per sample, the chunk's wall time divided by its four law
        evaluations per step. The sample at which a stop was detected is included.
    """
    stop = StopSpec() if stop is None else stop
    half = reference.stream()
    left = reference.stream(limit="left")
    X = np.concatenate([np.asarray(g0, float), np.asarray(phi0, float), form.state])
    law = (form.rhs, form.project, form.params, form.rate_slots, form.rate_base)
    if channel is not None and plant_geometry is None:
        raise ValueError("a perturbed continuous-time loop needs the plant's geometry (plant_geometry)")
    mismatch = plant_geometry is not None and form.geometry is not None
    mismatch = mismatch and tuple(map(float, plant_geometry)) != tuple(map(float, form.geometry))
    perturbed = channel is not None or mismatch
    margin = stop.singular_margin

    def prepare(k0, k1):
        m = k1 - k0
        rh, grid_h, grid_l = _grids(half, left, k0, k1, n_steps, dt)
        state = np.full((m, STATE_SIZE), np.nan)
        ctrl = np.full((m, signals.size), np.nan)
        pert, kept = (
            _perturbation(channel, plant_geometry, form, signals, k0, m) if perturbed else (_NONE, None)
        )
        sc = (float(dt), float(margin), m if k1 == n_steps else m + 1, int(k0))
        record = (law, X, (grid_h, grid_l), (state, ctrl), sc, pert)
        return record, rh.take(slice(0, None, 2)), kept

    def run(chunk):
        record, ref, kept = chunk
        state, ctrl = record[3]
        tns = np.zeros(state.shape[0], dtype=np.int64)
        k, why = _integrate(record, tns, n_steps, progress)
        return (
            k,
            why,
            lambda wall: RunResult.from_buffers(ref, state, ctrl, signals, tns, k, why, wall, perturbed=kept),
        )

    return drive_chunks(n_steps, dt, prepare, run, record_stride, on_chunk)


def _integrate(record, tns, n_steps: int, progress) -> tuple[int, Stop | None]:
    """The RK4 steps of one chunk, :data:`_KERNEL_STEPS` a kernel call (between them: the
    progress bar and the signals); returns (samples recorded, stop or None)."""
    law, X, (grid_h, grid_l), out_arrays, sc, pert = record
    dt, margin, _, k0 = sc
    m = tns.size
    heard = len(stop_signals.received())
    k = 0
    code = Status.OK
    try:
        while k < m:
            kc = min(m, k + _KERNEL_STEPS)
            c0 = time.perf_counter_ns()
            k_new, code = _RUN_CHUNK(law, X, k, kc, grid_h, grid_l, out_arrays, sc, pert)
            tns[k:k_new] = int((time.perf_counter_ns() - c0) / max(1, 4 * (k_new - k)))
            k = k_new
            if progress is not None:
                progress(k0 + k, n_steps)
            stop_signals.raise_if_received(heard)
            if code != Status.OK or k < kc:
                break
    except KeyboardInterrupt:
        return k, interrupted_stop((k0 + k) * dt)
    except Exception:
        if not stop_signals.arrived_since(heard):
            raise
        return k, interrupted_stop((k0 + k) * dt)  # the signal's exception, rewrapped on the way
    return k, _kernel_stop(Status(code), k0, k, dt, margin)


def _grids(half, left, k0: int, k1: int, n_steps: int, dt: float):
    """The reference of the steps k0 .. k1-1: its samples on the half-step grid (right limits),
    and the two grids' (g_r, v_r, eta_r, eta_r_dot, ratio) records (:func:`_run_chunk`)."""
    rh = half.sample(np.arange(2 * k0, min(2 * k1, 2 * n_steps - 1)) * (0.5 * dt))
    grid_h = (*(np.ascontiguousarray(a) for a in (rh.g_r, rh.v_r, rh.eta_r, rh.eta_r_dot)), _ratio(rh))
    t_left = np.arange(k0 + 1, min(k1 + 1, n_steps)) * dt
    if not t_left.size:  # a one-sample run takes no step
        return (
            rh,
            grid_h,
            (np.empty((0, 3)), np.empty((0, 3)), np.empty((0, 2)), np.empty((0, 2)), np.empty(0)),
        )
    rl = left.sample(t_left)
    grid_l = (*(np.ascontiguousarray(a) for a in (rl.g_r, rl.v_r, rl.eta_r, rl.eta_r_dot)), _ratio(rl))
    return rh, grid_h, grid_l


def _kernel_stop(code: Status, k0: int, k: int, dt: float, margin: float) -> Stop | None:
    """The stop of a kernel's status after its chunk's k samples, or None."""
    t_stop = (k0 + k - 1) * dt if code in ON_SAMPLE else (k0 + k) * dt  # a sample's stop keeps it
    if code in (Status.NEAR_SINGULAR, Status.SINGULAR_IN_HOLD):
        return Stop(
            StopReason.NEAR_SINGULAR_SHAPE,
            f"the shape came within {margin} rad of a singularity at t = {t_stop:.4f} s",
        )
    if code in (Status.NON_FINITE_COMMAND, Status.NON_FINITE_STATE):
        return Stop(StopReason.NON_FINITE, f"the closed loop became non-finite at t = {t_stop:.4f} s")
    return None


_NO_DRAWS = np.empty((0, 0))
_NONE = (
    0,
    identity_side(),
    identity_side(),
    np.empty(0),
    no_error,
    (_NO_DRAWS, _NO_DRAWS, _NO_DRAWS),
    (np.empty(STATE_SIZE), np.empty(0), np.empty(5)),
)


def _perturbation(channel, geometry, form, signals, k0: int, m: int) -> tuple[tuple, dict | None]:
    """The ``_PERTURBATION`` record of the chunk of m samples from k0, and its output buffers.

    Flag 1: the plant's kinematics under the law's command, read unperturbed (a model mismatch
    alone: what the law reads is the truth, so its own z is the true one, as in the
    zero-order-hold loop); 2: a channel as well, whose measured and applied values and the true
    state's z are recorded."""
    work = (np.empty(STATE_SIZE), np.empty(5 + form.state.size), np.empty(5))
    error = no_error if form.error is None else form.error
    geo = np.array([float(geometry[0]), float(geometry[1])])
    if channel is None:
        side = identity_side()
        return (1, side, side, geo, error, (_NO_DRAWS, _NO_DRAWS, _NO_DRAWS), work), None
    sensing, actuation = channel.records(k0, m)
    buffers = {"measured": np.full((m, STATE_SIZE), np.nan), "applied": np.full((m, 2), np.nan)}
    z_rows = m if "z" in signals and form.error is not None else 0
    z_true = np.full((z_rows, 5), np.nan)
    if "z" in signals:
        buffers["z_true"] = z_true
    rec = (2, sensing, actuation, geo, error, (buffers["measured"], buffers["applied"], z_true), work)
    return rec, buffers


def continuous_problem(channel) -> str | None:
    """Why a channel cannot act on a continuous-time loop, or None: its stages must be stateless
    (noise, bias and quantisation of the sensors, a rate limit, a plugin's stateless stage). A
    delay or a slew limit evolves once per control instant, which a continuous-time loop does not
    have."""
    for side in (channel.sensing, channel.actuation):
        for stage in side.stages:
            if stage.state.size:
                return stage.kernel.__name__
    return None


__all__ = ["continuous_problem", "run_continuous"]
