"""The zero-order-hold loop of :mod:`snakectl.loop` for the TF law on the MuJoCo plant, compiled.

Same loop, same order of operations and the same numbers as ``run_loop(MujocoPlant, TFController)``
(a test holds them equal), but the controller call, the command filter, ``mj_step``, the
lift-off count and the slip log all run in one nopython kernel, returning to Python every few
thousand control instants for the progress bar, MuJoCo's warnings and Ctrl-C. With the
controller at every physics step this costs about 1.3 bare ``mj_step`` calls per step
(``scripts/bench_mujoco.py``) against about 5 for the Python loop.
"""

from __future__ import annotations

import math
import time

import numpy as np

from snakectl.controller import OUT_SIZE, TFController
from snakectl.loop import DEFAULT_STOP, RunResult, StopConditions
from snakectl.plants import _mujoco_kernels as K
from snakectl.plants.base import STATE_SIZE, PlantError
from snakectl.plants.mujoco_plant import _BLOCK, MujocoPlant
from snakectl.reference import ReferenceSamples

#: Control instants per call of the kernel.
_CHUNK = 4000


def run_tf_mujoco(
    plant: MujocoPlant,
    controller: TFController,
    ref: ReferenceSamples,
    dt: float,
    stop: StopConditions = DEFAULT_STOP,
    progress=None,
) -> RunResult:
    """:func:`snakectl.loop.run_loop` for a :class:`TFController` on a :class:`MujocoPlant`.

    Parameters and result as for :func:`snakectl.loop.run_loop`; ``controller_ns`` holds, per
    sample, the chunk's wall time per control instant (controller and physics together).
    """
    n = ref.t.size
    state = np.full((n, STATE_SIZE), np.nan)
    ctrl = np.full((n, OUT_SIZE), np.nan)
    tns = np.zeros(n, dtype=np.int64)
    G, V, E, ED = (np.ascontiguousarray(a) for a in (ref.g_r, ref.v_r, ref.eta_r, ref.eta_r_dot))
    n_sub = max(1, round(dt / plant.timestep))
    d = plant.data
    ma, da = plant.model._address, d._address
    meas = np.empty(STATE_SIZE)
    out = np.empty(OUT_SIZE)
    pending = np.zeros(1, dtype=np.int64)
    lim = math.pi - stop.singular_margin
    reason = message = None
    k = 0
    wall0 = time.perf_counter()
    try:
        while k < n:
            k1 = min(n, k + _CHUNK)
            c0 = time.perf_counter_ns()
            k_new, code = K.tf_chunk(
                k,
                k1,
                n_sub,
                ma,
                da,
                d.qpos,
                d.qvel,
                d.ctrl,
                d.actuator_force,
                d.sensordata,
                plant._iv,
                plant._fv,
                plant._st,
                plant._lifted,
                plant._blocks[-1],
                G,
                V,
                E,
                ED,
                controller.alpha,
                controller._cp,
                dt,
                lim,
                stop.singular_margin,
                state,
                ctrl,
                meas,
                out,
                pending,
            )
            tns[k:k_new] = (time.perf_counter_ns() - c0) // max(1, k_new - k)
            k = k_new
            plant.time = plant._steps * plant.timestep
            if code == K.LOG_FULL:
                plant._blocks.append(np.empty((_BLOCK, plant.layout.width)))
            elif code == K.NEAR_SINGULAR:
                reason = "near_singular_shape"
                p1, p2 = state[k, 3], state[k, 4]
                message = (
                    f"the shape phi=({p1:.4f}, {p2:.4f}) rad came within {stop.singular_margin} rad "
                    f"of a singularity at t = {ref.t[k]:.4f} s"
                )
                break
            elif code == K.NON_FINITE and k < n and not np.all(np.isfinite(ctrl[k])):
                reason, message = (
                    "non_finite_command",
                    f"the controller returned a non-finite command at t = {ref.t[k]:.4f} s",
                )
                break
            elif code != K.OK:
                try:
                    plant._raise(code)
                except PlantError as exc:
                    reason, message = exc.reason, str(exc)
                break
            plant._check_warnings(f"t <= {plant.time:.4f} s")
            if progress is not None:
                progress(k, n)
    except PlantError as exc:
        reason, message = exc.reason, str(exc)
    except KeyboardInterrupt:
        reason, message = "interrupted", f"interrupted by the user at t = {plant.time:.4f} s"
    wall = time.perf_counter() - wall0
    return RunResult.from_buffers(ref, state, ctrl, tns, k, reason, message, wall)


__all__ = ["run_tf_mujoco"]
