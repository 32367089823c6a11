"""The closed loop: a fixed control rate, a zero-order hold, and stop conditions.

At every control instant ``t_k = k dt`` the loop reads the plant, evaluates the controller
against the reference sampled at t_k, and holds the resulting joint-rate command for dt. The
whole history is kept in memory at the control rate (about 0.4 kB per step), so metrics are
computed on every sample; files may be written at a lower rate.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from snakectl.controller import OUT_SIZE, OUT_SLICES, TFController
from snakectl.plants.base import STATE_SIZE, Plant, PlantError
from snakectl.reference import ReferenceSamples


@dataclass(frozen=True)
class StopConditions:
    """When the loop gives up before the end.

    Attributes
    ----------
    singular_margin : float
        Stop when ``|phi_i| > pi - singular_margin`` or ``|phi1 - phi2| < singular_margin``,
        rad: the shape is about to make A_phi singular.
    """

    singular_margin: float = 0.02


#: The stop conditions used when none are given.
DEFAULT_STOP = StopConditions()


@dataclass
class RunResult:
    """Everything a run produced, at the control rate.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Control instants, s.
    state : ndarray, shape (n, STATE_SIZE)
        Plant measurements at t (layout :data:`snakectl.plants.base.STATE_FIELDS`).
    ctrl : ndarray, shape (n, OUT_SIZE)
        Controller outputs at t (layout :data:`snakectl.controller.OUT_FIELDS`).
    ref : ReferenceSamples
        Reference at t.
    controller_ns : ndarray, shape (n,)
        Wall time of each controller evaluation, ns.
    completed : bool
        True if the loop reached the scenario's duration.
    stop_reason : str or None
        Machine-readable cause when not completed.
    stop_message : str or None
        Human-readable cause.
    wall_s : float
        Wall time of the loop, s.
    """

    t: np.ndarray
    state: np.ndarray
    ctrl: np.ndarray
    ref: ReferenceSamples
    controller_ns: np.ndarray
    completed: bool
    stop_reason: str | None
    stop_message: str | None
    wall_s: float

    @classmethod
    def from_buffers(cls, ref: ReferenceSamples, state, ctrl, controller_ns, m: int, reason, message, wall_s):
        """The first m samples of a loop's buffers (at least one), stopped for ``reason`` if not None."""
        m = max(1, min(m, ref.t.size))
        return cls(
            t=ref.t[:m],
            state=state[:m],
            ctrl=ctrl[:m],
            ref=ref.take(slice(m)),
            controller_ns=controller_ns[:m],
            completed=reason is None,
            stop_reason=reason,
            stop_message=message,
            wall_s=wall_s,
        )

    def ctrl_field(self, name: str) -> np.ndarray:
        """A named block of the controller outputs, shape (n, k)."""
        return self.ctrl[:, OUT_SLICES[name]]

    @property
    def z(self) -> np.ndarray:
        """(z_g, z_eta), shape (n, 5)."""
        return self.ctrl_field("z")

    @property
    def z_norm(self) -> np.ndarray:
        """||z||, shape (n,)."""
        return np.linalg.norm(self.z, axis=1)

    @property
    def g(self) -> np.ndarray:
        """Pose of R_c, shape (n, 3)."""
        return self.state[:, 0:3]

    @property
    def phi(self) -> np.ndarray:
        """Joint angles, shape (n, 2), rad."""
        return self.state[:, 3:5]


def run_loop(
    plant: Plant,
    controller: TFController,
    ref: ReferenceSamples,
    dt: float,
    stop: StopConditions = DEFAULT_STOP,
    progress=None,
) -> RunResult:
    """Run the closed loop on the reference's time grid.

    Parameters
    ----------
    plant : Plant
        Already reset to the initial state.
    controller : TFController
        With its initial alpha.
    ref : ReferenceSamples
        Reference on ``t_k = k dt``.
    dt : float
        Control period, s.
    stop : StopConditions
    progress : callable, optional
        Called as ``progress(k, n)`` about a hundred times per run.

    Returns
    -------
    RunResult
        Truncated to the samples reached if the run stopped early. A KeyboardInterrupt stops
        the loop and is reported as ``stop_reason = "interrupted"``.
    """
    n = ref.t.size
    state = np.empty((n, STATE_SIZE))
    ctrl = np.full((n, OUT_SIZE), np.nan)
    tns = np.zeros(n, dtype=np.int64)
    meas = np.empty(STATE_SIZE)
    g_r, v_r, eta_r, eta_r_dot = ref.g_r, ref.v_r, ref.eta_r, ref.eta_r_dot
    cmd = OUT_SLICES["phi_dot_cmd"]
    lim = math.pi - stop.singular_margin
    gap = stop.singular_margin
    every = max(1, n // 100)
    reason = message = None
    k = 0
    perf = time.perf_counter_ns
    wall0 = time.perf_counter()
    try:
        for k in range(n):
            plant.observe(meas)
            state[k] = meas
            p1, p2 = meas[3], meas[4]
            if abs(p1) > lim or abs(p2) > lim or abs(p1 - p2) < gap:
                reason = "near_singular_shape"
                message = (
                    f"the shape phi=({p1:.4f}, {p2:.4f}) rad came within "
                    f"{stop.singular_margin} rad of a singularity at t = {ref.t[k]:.4f} s"
                )
                break
            t0 = perf()
            out = controller.update(meas[0:3], meas[3:5], g_r[k], v_r[k], eta_r[k], eta_r_dot[k], dt)
            tns[k] = perf() - t0
            ctrl[k] = out
            if not math.isfinite(out[6] + out[7]):
                reason = "non_finite_command"
                message = f"the controller returned a non-finite command at t = {ref.t[k]:.4f} s"
                break
            if k + 1 < n:
                plant.step(out[cmd], dt)
            if progress is not None and k % every == 0:
                progress(k, n)
        else:
            k = n
    except PlantError as exc:
        reason, message = exc.reason, str(exc)
        k += 1
    except KeyboardInterrupt:
        reason, message = "interrupted", f"interrupted by the user at t = {ref.t[k]:.4f} s"
    wall = time.perf_counter() - wall0
    m = k if reason is not None else n
    return RunResult.from_buffers(ref, state, ctrl, tns, m, reason, message, wall)


__all__ = ["DEFAULT_STOP", "RunResult", "StopConditions", "run_loop"]
