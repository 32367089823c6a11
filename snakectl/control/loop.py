"""The contract of a compiled control instant: the kernel signatures, and the records a loop
passes through a plant's hold kernel.

A control instant reads the plant's measurement, passes it through the sensing stages of the
perturbation channel, evaluates the controller, passes the command through the actuation stages
and hands the plant the joint rates to hold. Its rules are written once
(:func:`snakectl.sim.instant.control_instant`); a plant's compiled hold loop (the kinematic
model's RK4 hold, MuJoCo's physics steps) receives that kernel as a first-class function of
:data:`INSTANT` with the :data:`LOOP` record, and never looks inside the record. The types live
here, below the plants, so that both sides compile against the same signatures and every
kernel is cached on disk (a kernel typed on a dispatcher object would compile again in every
process).

Records (numba tuples; every array C-contiguous float64 unless said):

``LAW``
    ``(step, error, params, state, rate_slots, rate_base)``: the controller's kernel of
    :data:`STEP`, its tracking-error kernel of :data:`ERROR` (a no-op for a controller without
    one), its parameters and state, and the entries of ``params`` that are rates (int64) with
    their values at ratio 1.
``REF``
    ``(t, g_r, v_r, eta_r, eta_r_dot, ratio)`` on the chunk's control instants: (m,), (m, 3),
    (m, 3), (m, 2), (m, 2), (m,).
``SIDE``
    ``(n, stages, params, states, draws)``: ``n`` stages in use of :data:`N_SLOTS`, each a
    kernel of :data:`STAGE` with its parameters, its state and its standard normal draws for the
    chunk (m, n_draws).
``CHANNEL``
    ``(sensing, actuation)``, two ``SIDE`` records.
``OUT``
    ``(state, ctrl, measured, applied, z_true)``: per instant of the chunk, the true
    measurement, the controller's output, what it read, what the actuators held and the true
    state's tracking error (the last three written only when ``flags`` ask).
``WORK``
    ``(meas, seen, out, u, z)``: the instant's buffers: the true measurement (the plant writes
    it), what the controller reads, its output, the joint rates to hold (rad/s, the instant
    writes them), the true tracking error.
``SCALARS``
    ``(dt, margin, n_hold, k_base, flags)``: the control period (s), ``stop.singular_margin``
    (rad), the chunk-local index from which no command is held (the run's last instant), the
    run's instant of the chunk's index 0, and :data:`RECORD_PERTURBED` | :data:`RECORD_Z_TRUE`.
``LOOP``
    ``(LAW, REF, CHANNEL, OUT, WORK, SCALARS)``.
"""

from __future__ import annotations

import numpy as np
from numba import types

from snakectl.lie.jit import jit_signature

_F = types.float64
_I = types.int64
_V = types.float64[::1]
_M = types.float64[:, ::1]
_IV = types.int64[::1]

#: A controller's kernel: ``step(t, meas, g_r, v_r, eta_r, eta_r_dot, params, state, dt, out)``
#: writes its output vector into ``out`` and moves ``state`` to ``t + dt`` (t, dt in s).
STEP = types.void(_F, _V, _V, _V, _V, _V, _V, _V, _F, _V)
#: A controller's tracking error of a measurement at the instant: ``error(meas, g_r, eta_r, params,
#: state, y, z_out)``, called after ``step`` with the instant's output ``y`` (computed at the state
#: before the step moved it on), so that a controller can reuse what y holds of that state (the TF
#: law: its transverse function value f) instead of evaluating it again.
ERROR = types.void(_V, _V, _V, _V, _V, _V, _V)
#: A channel stage: ``stage(k, params, state, draws, x)`` moves x (a measurement, or the two joint
#: rates) in place at the run's control instant k, with the instant's standard normal draws.
STAGE = types.void(_I, _V, _V, _V, _V)
#: Stage slots per side of the channel (sensing, actuation): the built-in terms use two a side.
N_SLOTS = 6

LAW = types.Tuple((types.FunctionType(STEP), types.FunctionType(ERROR), _V, _V, _IV, _V))
REF = types.Tuple((_V, _M, _M, _M, _M, _V))
SIDE = types.Tuple(
    (
        _I,
        types.UniTuple(types.FunctionType(STAGE), N_SLOTS),
        types.UniTuple(_V, N_SLOTS),
        types.UniTuple(_V, N_SLOTS),
        types.UniTuple(_M, N_SLOTS),
    )
)
CHANNEL = types.Tuple((SIDE, SIDE))
OUT = types.UniTuple(_M, 5)
WORK = types.UniTuple(_V, 5)
SCALARS = types.Tuple((_F, _F, _I, _I, _I))
LOOP = types.Tuple((LAW, REF, CHANNEL, OUT, WORK, SCALARS))
#: The instant itself: ``instant(j, loop) -> Status`` for the chunk-local index j, the true
#: measurement already in ``WORK.meas``; on ``Status.OK`` the joint rates to hold are in ``WORK.u``.
INSTANT = _I(_I, LOOP)

#: ``flags``: keep what the controller read and what the actuators held.
RECORD_PERTURBED = 1
#: ``flags``: keep the true state's tracking error (the controller reads a perturbed one).
RECORD_Z_TRUE = 2


@jit_signature(STAGE)
def identity_stage(k, params, state, draws, x):
    """A stage that leaves x as it is: the channel's unused slots."""


@jit_signature(ERROR)
def no_error(meas, g_r, eta_r, params, state, y, z_out):
    """The tracking error of a controller without one: NaN."""
    z_out[:] = np.nan


def identity_side() -> tuple:
    """The ``SIDE`` record of a side without stages: what an unperturbed loop passes."""
    empty, no_draws = np.empty(0), np.empty((0, 0))
    return (0, (identity_stage,) * N_SLOTS, (empty,) * N_SLOTS, (empty,) * N_SLOTS, (no_draws,) * N_SLOTS)


def as_kernel(fn, signature):
    """``fn`` (a numba dispatcher, or a plain function) as a kernel compiled for ``signature``,
    which a compiled loop can take as a first-class function: ``fn`` itself if it was compiled
    for exactly that signature, else a new dispatcher of its Python function, cached on disk."""
    import numba

    sigs = getattr(fn, "signatures", None)
    if sigs is not None and getattr(fn, "_can_compile", True) is False and signature.args in sigs:
        return fn
    return numba.njit(signature, cache=True, nogil=True, fastmath=False, error_model="numpy")(
        getattr(fn, "py_func", fn)
    )


__all__ = [
    "CHANNEL",
    "ERROR",
    "INSTANT",
    "LAW",
    "LOOP",
    "N_SLOTS",
    "OUT",
    "RECORD_PERTURBED",
    "RECORD_Z_TRUE",
    "REF",
    "SCALARS",
    "SIDE",
    "STAGE",
    "STEP",
    "WORK",
    "as_kernel",
    "identity_side",
    "identity_stage",
    "no_error",
]
