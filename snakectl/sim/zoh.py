"""The zero-order-hold loop: a fixed control rate, the command held over each period, stops.

At every control instant ``t_k = k dt`` the loop reads the plant, hands the controller the
observation and the reference sampled at t_k, and holds the returned joint-rate command for
dt. The whole history is kept in memory at the control rate (about 0.4 kB per step), so
metrics are computed on every sample; files may be written at a lower rate.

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
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE, Plant, PlantError
from snakectl.reference.table import ReferenceSamples
from snakectl.sim.result import RunResult
from snakectl.sim.stop import Stop, StopSpec, interrupted_stop, non_finite_stop, shape_stop


def run_zoh(
    plant: Plant,
    controller: Controller,
    ref: ReferenceSamples,
    dt: float,
    stop: StopSpec | None = None,
    progress=None,
    compiled: bool = True,
) -> RunResult:
    """Run the closed loop on the reference's time grid under a zero-order hold.

    Parameters
    ----------
    plant : Plant
        Already reset to the initial state.
    controller : Controller
        Already reset (:meth:`~snakectl.control.base.Controller.reset`).
    ref : ReferenceSamples
        Reference on ``t_k = k dt``.
    dt : float
        Control period, s.
    stop : StopSpec, optional
    progress : callable, optional
        Called as ``progress(k, n)`` about a hundred times per run.
    compiled : bool
        Use the plant's compiled loop when both plant and controller offer one.

    Returns
    -------
    RunResult
        Truncated to the samples reached if the run stopped early. A KeyboardInterrupt stops
        the loop and is reported as ``stop_reason = "interrupted"``.
    """
    stop = StopSpec() if stop is None else stop
    n = ref.t.size
    state = np.full((n, STATE_SIZE), np.nan)
    ctrl = np.full((n, controller.signals.size), np.nan)
    tns = np.zeros(n, dtype=np.int64)
    kernel = controller.compiled() if (compiled and hasattr(plant, "run_compiled")) else None
    wall0 = time.perf_counter()
    if kernel is not None:
        k, why = _run_compiled(plant, kernel, ref, dt, stop, state, ctrl, tns, progress)
    else:
        k, why = _run_python(plant, controller, ref, dt, stop, state, ctrl, tns, progress)
    wall = time.perf_counter() - wall0
    return RunResult.from_buffers(ref, state, ctrl, controller.signals, tns, k, why, wall)


def _run_python(plant, controller, ref, dt, stop, state, ctrl, tns, progress) -> tuple[int, Stop | None]:
    n = ref.t.size
    meas = np.empty(STATE_SIZE)
    g, phi, phi_dot = meas[M_G : M_G + 3], meas[M_PHI : M_PHI + 2], meas[M_PHI_DOT : M_PHI_DOT + 2]
    t, g_r, v_r, eta_r, eta_r_dot = ref.t, ref.g_r, ref.v_r, ref.eta_r, ref.eta_r_dot
    margin = stop.singular_margin
    every = max(1, n // 100)
    why = None
    k = 0
    perf = time.perf_counter_ns
    try:
        for k in range(n):
            plant.observe(meas)
            state[k] = meas
            why = shape_stop(phi, margin, float(t[k]))
            if why is not None:
                break
            obs = Observation(float(t[k]), g, phi, phi_dot, g_r[k], v_r[k], eta_r[k], eta_r_dot[k])
            t0 = perf()
            out = controller.command(obs, dt)
            tns[k] = perf() - t0
            ctrl[k] = out
            if not math.isfinite(out[CMD] + out[CMD + 1]):
                why = non_finite_stop(float(t[k]))
                break
            if k + 1 < n:
                plant.step(out[CMD : CMD + 2], dt)
            if progress is not None and k % every == 0:
                progress(k, n)
        else:
            k = n
    except PlantError as exc:
        why = Stop(exc.reason, str(exc))
        k += 1
    except KeyboardInterrupt:
        why = interrupted_stop(float(t[k]))
    return (k if why is not None else n), why


def _run_compiled(plant, kernel, ref, dt, stop, state, ctrl, tns, progress) -> tuple[int, Stop | None]:
    n = ref.t.size
    k = 0
    why = None
    try:
        while k < n:
            c0 = time.perf_counter_ns()
            k_new, why = plant.run_compiled(kernel, ref, dt, stop.singular_margin, k, state, ctrl)
            tns[k:k_new] = (time.perf_counter_ns() - c0) // max(1, k_new - k)
            k = k_new
            if why is not None:
                break
            if progress is not None:
                progress(k, n)
    except KeyboardInterrupt:
        why = interrupted_stop(float(plant.time))
    return k, why


__all__ = ["run_zoh"]
