"""The rules of one control instant, written once and compiled: every loop drives them.

At the run's control instant k (chunk-local index j), with the plant's true measurement m_k:

1. record m_k; stop on it (:data:`Status.NEAR_SINGULAR`) if its shape lies within
   ``stop.singular_margin`` of a singular one: the law is undefined there;
2. pass it through the channel's sensing stages: what the controller reads, s_k;
3. set the controller's rate entries for the clock's slow-down of the instant
   (``params[rate_slots] = rate_base / ratio_k``);
4. evaluate the controller on s_k: its output c_k, recorded; with a perturbed channel, the true
   state's tracking error z(m_k) at the controller's state of the instant (from c_k: the run's
   metrics are the true snake's); stop (:data:`Status.NON_FINITE_COMMAND`) if the command is not
   finite;
5. pass the command through the actuation stages: the joint rates u_k the actuators hold;
6. the run's last instant holds nothing (:data:`Status.END`); any other hands u_k to the plant.

:func:`control_instant` is that instant for a compiled loop: a plant's hold kernel receives it as
a first-class function (:data:`snakectl.control.loop.INSTANT`) and calls it between its
``observe`` and its hold. :func:`run_side` is step 2 or 5 alone, for a loop
whose controller is not compiled (the Python reference loop of :mod:`snakectl.sim.zoh`, an
environment's policy): the same stage kernels, called from Python.
"""

from __future__ import annotations

import math

from snakectl.control.base import CMD
from snakectl.control.loop import INSTANT, RECORD_PERTURBED, RECORD_Z_TRUE
from snakectl.core.stop import Status
from snakectl.kinematics.snake import near_singular
from snakectl.lie.jit import jit_inline, jit_signature
from snakectl.plants.base import M_PHI


@jit_inline
def apply_side(side, k, j, x):
    """The stages of one side of the channel, in order, on x at instant k (chunk row j), for a
    compiled caller: inlined into it, since a call that passes the side's record (its stages,
    their parameters, states and draws) costs more than the stages of an identity channel do."""
    n, stages, params, states, draws = side
    for i in range(n):
        stages[i](k, params[i], states[i], draws[i][j], x)


def run_side(side, k, j, x):
    """:func:`apply_side` for a caller in Python (a loop whose controller is not compiled): the
    same stage kernels in the same order, each called from Python. Handing the whole record to one
    compiled call would cost more than the stages: numba types (or unboxes) its six first-class
    functions and eighteen arrays at every call, about a millisecond."""
    n, stages, params, states, draws = side
    for i in range(n):
        stages[i](k, params[i], states[i], draws[i][j], x)


@jit_signature(INSTANT)
def control_instant(j, loop):
    """One control instant (the module's rules) at chunk row j; returns a :class:`Status`."""
    law, ref, chan, out, work, sc = loop
    step, error, params, cstate, slots, base = law
    t, g_r, v_r, eta_r, eta_r_dot, ratio = ref
    state_out, ctrl_out, measured_out, applied_out, z_out = out
    meas, seen, y, u, z = work
    dt, margin, n_hold, k_base, flags = sc
    state_out[j, :] = meas
    if near_singular(meas[M_PHI], meas[M_PHI + 1], margin):
        return Status.NEAR_SINGULAR
    k = k_base + j
    seen[:] = meas
    if chan[0][0]:  # (an identity side: nothing to unpack)
        apply_side(chan[0], k, j, seen)
    if flags & RECORD_PERTURBED:
        measured_out[j, :] = seen
    for i in range(slots.size):
        params[slots[i]] = base[i] / ratio[j]
    step(t[j], seen, g_r[j], v_r[j], eta_r[j], eta_r_dot[j], params, cstate, dt, y)
    ctrl_out[j, :] = y
    if flags & RECORD_Z_TRUE:
        error(meas, g_r[j], eta_r[j], params, cstate, y, z)
        z_out[j, :] = z
    if not (math.isfinite(y[CMD]) and math.isfinite(y[CMD + 1])):
        return Status.NON_FINITE_COMMAND
    u[0] = y[CMD]
    u[1] = y[CMD + 1]
    if chan[1][0]:
        apply_side(chan[1], k, j, u)
    if flags & RECORD_PERTURBED:
        applied_out[j, :] = u
    if j >= n_hold - 1:
        return Status.END
    return Status.OK


#: Status codes a loop keeps the sample of (found on the sample itself, not inside a hold).
ON_SAMPLE = (Status.NEAR_SINGULAR, Status.NON_FINITE_COMMAND)

__all__ = ["ON_SAMPLE", "apply_side", "control_instant", "run_side"]
