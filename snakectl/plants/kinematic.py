"""The exact kinematic model (9)-(10): the paper's own setting.

Under a zero-order hold the joint rate u is constant over the period, so the shape moves
exactly linearly, ``phi(t) = phi0 + u t``, and the body velocity is the known function of time
``v(t) = A_phi(phi(t))^-1 u``. The pose then solves ``g_dot = X(g) C v(t)``, integrated by
classical RK4 on sub-steps small enough that the shape turns by at most
``max_phi_step`` (default 5 mrad) per sub-step; a test measures the resulting accuracy against
a tight adaptive solver.
"""

from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal

import numpy as np
from numba import types
from pydantic import Field

from snakectl.control.loop import INSTANT, LOOP
from snakectl.core.registry import register
from snakectl.core.spec import Spec, bounded
from snakectl.core.stop import Status, Stop, StopReason
from snakectl.kinematics.snake import det_A_phi
from snakectl.lie.jit import entry_point, jit, jit_signature
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE, Geometry, PlantError

_V = types.float64[::1]

#: |det A_phi| below this is treated as a singular shape.
DET_FLOOR = 1e-9


class KinematicPlantSpec(Spec):
    """The exact kinematic model (9)-(10) under a zero-order hold."""

    type: Literal["kinematic"] = "kinematic"
    """``kinematic``: the exact model (9)-(10)."""
    max_phi_step: Annotated[float, Field(gt=0.0, le=0.1)] = 5e-3
    """Largest joint-angle change per RK4 sub-step of a hold (``zoh`` mode), rad."""
    link_length: bounded(0.0, 100.0) = 1.0
    """Axle-to-adjacent-joint distance L, m (the paper's is 1); the controller's kinematics take the
    same L unless ``perturbations.model_mismatch`` says otherwise.
    """

    #: The kinematic model is the ODE a continuous-time run integrates.
    supports_continuous: ClassVar[bool] = True

    def control_period_problem(self, dt: float) -> str | None:
        """Any period can be held exactly."""
        return None


@jit
def pose_rate(theta, phi, u, gamma, link_length):
    """The pose rate (x_dot m/s, y_dot m/s, theta_dot rad/s) of R_c under the joint rates u (rad/s)
    at heading theta (rad) and shape phi (rad): ``X(g) C_gamma A_phi,L(phi)^-1 u``, (9)-(10)."""
    a00 = math.sin(phi[0])
    a01 = -1.0 - math.cos(phi[0])
    a10 = -math.sin(phi[1])
    a11 = 1.0 + math.cos(phi[1])
    det = a00 * a11 - a01 * a10
    vl = link_length * (a11 * u[0] - a01 * u[1]) / det  # A_phi,L^-1 = diag(L, 1) A_phi^-1
    vth = (-a10 * u[0] + a00 * u[1]) / det
    psi = theta - gamma
    return vl * math.cos(psi), vl * math.sin(psi), vth


@jit
def _crosses(a, b, c):
    """Does the segment [a, b] (any order) contain a point of c + 2 pi Z?"""
    lo = min(a, b)
    hi = max(a, b)
    two_pi = 2.0 * math.pi
    return math.floor((hi - c) / two_pi) >= math.ceil((lo - c) / two_pi)


@jit
def crosses_singularity(phi0, u, dt):
    """Whether the straight shape path phi0 + u t, t in [0, dt], meets a singular shape.

    The singular shapes of A_phi are phi1 - phi2 in 2 pi Z and phi_i in pi + 2 pi Z
    (det A_phi = 4 sin((phi1 - phi2)/2) cos(phi1/2) cos(phi2/2)). Each is a level set of a
    function linear in t, so crossing it is decided exactly, including between RK4 nodes.
    """
    d0 = phi0[0] - phi0[1]
    d1 = d0 + (u[0] - u[1]) * dt
    if _crosses(d0, d1, 0.0):
        return True
    for i in range(2):
        if _crosses(phi0[i], phi0[i] + u[i] * dt, math.pi):
            return True
    return False


@jit
def integrate_hold(state, u, dt, gamma, max_phi_step, link_length):
    """Advance ``state = (x, y, theta, phi1, phi2, phi1_dot, phi2_dot)`` in place.

    Parameters
    ----------
    state : ndarray, shape (7,)
        Measurement-layout state; updated in place.
    u : ndarray, shape (2,)
        Joint rates held over the period, rad/s.
    dt : float
        Period, s.
    gamma : float
        gamma*, rad.
    max_phi_step : float
        Largest joint-angle change per RK4 sub-step, rad.
    link_length : float
        Axle-to-joint distance L, m.

    Returns
    -------
    float
        The smallest |det A_phi| met at the RK4 nodes; 0 if the shape path meets a singular
        shape anywhere in the period (the state is then left unchanged).
    """
    umax = max(abs(u[0]), abs(u[1]))
    n = max(1, int(math.ceil(umax * dt / max_phi_step)))  # noqa: RUF046 (numba typing)
    h = dt / n
    x, y, th = state[M_G], state[M_G + 1], state[M_G + 2]
    phi0 = state[M_PHI : M_PHI + 2].copy()
    if crosses_singularity(phi0, u, dt):
        return 0.0
    p = np.empty(2)
    det_min = abs(det_A_phi(phi0))
    for i in range(n):
        t0 = i * h
        p[:] = phi0 + u * t0
        k1x, k1y, k1t = pose_rate(th, p, u, gamma, link_length)
        p[:] = phi0 + u * (t0 + 0.5 * h)
        dm = abs(det_A_phi(p))
        if dm < det_min:
            det_min = dm
        if dm < DET_FLOOR:
            return 0.0
        k2x, k2y, k2t = pose_rate(th + 0.5 * h * k1t, p, u, gamma, link_length)
        k3x, k3y, k3t = pose_rate(th + 0.5 * h * k2t, p, u, gamma, link_length)
        p[:] = phi0 + u * (t0 + h)
        dm = abs(det_A_phi(p))
        if dm < det_min:
            det_min = dm
        if dm < DET_FLOOR:
            return 0.0
        k4x, k4y, k4t = pose_rate(th + h * k3t, p, u, gamma, link_length)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        y += h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
        th += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
    state[M_G] = x
    state[M_G + 1] = y
    state[M_G + 2] = th
    state[M_PHI : M_PHI + 2] = phi0 + u * dt
    state[M_PHI_DOT : M_PHI_DOT + 2] = u
    return det_min


@jit_signature(
    types.UniTuple(types.int64, 2)(types.int64, types.int64, _V, _V, _V, types.FunctionType(INSTANT), LOOP)
)
def zoh_chunk(j0, j1, x, geo, clock, instant, loop):
    """The zero-order-hold loop over the chunk rows j0 .. j1-1, compiled: at each instant the
    state x is measured, the control instant ``instant`` (:mod:`snakectl.sim.instant`) runs on
    ``loop`` and its joint rates are held for a period by :func:`integrate_hold`.

    ``geo``: (gamma* rad, max_phi_step rad, L m, dt s); ``clock[0]``: the plant's time, s, moved
    by dt a hold. Returns (rows recorded, :class:`~snakectl.core.stop.Status`)."""
    work = loop[4]
    meas, u = work[0], work[3]
    for j in range(j0, j1):
        meas[:] = x
        code = instant(j, loop)
        if code == Status.END:
            return j + 1, Status.OK
        if code != Status.OK:
            return j + 1, code
        det_min = integrate_hold(x, u, geo[3], geo[0], geo[1], geo[2])
        clock[0] += geo[3]
        if det_min < DET_FLOOR:
            return j + 1, Status.SINGULAR_IN_HOLD
        for i in range(x.size):
            if not math.isfinite(x[i]):
                return j + 1, Status.NON_FINITE_STATE
    return j1, Status.OK


#: :func:`zoh_chunk`'s compiled entry (:func:`~snakectl.lie.jit.entry_point`: no typing of the record).
_ZOH_CHUNK = entry_point(zoh_chunk)


class KinematicPlant:
    """The kinematic model (9)-(10) under a zero-order hold of the joint rates.

    Parameters
    ----------
    gamma : float
        gamma*, rad (fixes where R_c sits on the mid-segment).
    max_phi_step : float, optional
        Largest joint-angle change per RK4 sub-step, rad.
    link_length : float, optional
        Axle-to-joint distance L, m (the paper's 1).
    """

    name = "kinematic"

    def __init__(
        self, gamma: float, max_phi_step: float = KinematicPlantSpec().max_phi_step, link_length: float = 1.0
    ):
        self.gamma = float(gamma)
        self.max_phi_step = float(max_phi_step)
        self.link_length = float(link_length)
        #: drawn with the MuJoCo model's default wheels
        self.geometry = Geometry(link_length=self.link_length)
        self._state = np.zeros(STATE_SIZE)
        self.time = 0.0

    @classmethod
    def from_spec(cls, spec: KinematicPlantSpec, gamma: float) -> KinematicPlant:
        """The plant a validated spec describes."""
        return cls(gamma, max_phi_step=spec.max_phi_step, link_length=spec.link_length)

    def reset(self, g0, phi0) -> None:
        self._state[M_G : M_G + 3] = g0
        self._state[M_PHI : M_PHI + 2] = phi0
        self._state[M_PHI_DOT : M_PHI_DOT + 2] = 0.0
        self.time = 0.0
        if abs(det_A_phi(self._state[M_PHI : M_PHI + 2])) < DET_FLOOR:
            raise PlantError(StopReason.SINGULAR_SHAPE, f"initial shape phi={tuple(phi0)} is singular")

    def observe(self, out) -> None:
        out[:] = self._state

    def step(self, phi_dot_cmd, dt) -> None:
        det_min = integrate_hold(
            self._state, phi_dot_cmd, dt, self.gamma, self.max_phi_step, self.link_length
        )
        self.time += dt
        if det_min < DET_FLOOR:
            raise self._error(Status.SINGULAR_IN_HOLD, dt)
        if not np.all(np.isfinite(self._state)):
            raise self._error(Status.NON_FINITE_STATE, dt)

    def _error(self, code: Status, dt: float) -> PlantError:
        if code == Status.SINGULAR_IN_HOLD:
            return PlantError(
                StopReason.SINGULAR_SHAPE,
                f"the shape reached a singularity (det A_phi ~ 0) during t in "
                f"[{self.time - dt:.4f}, {self.time:.4f}] s",
            )
        return PlantError(StopReason.NON_FINITE, f"the state became non-finite at t = {self.time:.4f} s")

    def run_compiled(self, instant, loop: tuple, j: int, j1: int) -> tuple[int, Stop | None]:
        """The zero-order-hold loop over the chunk rows j .. j1-1 in one kernel (:func:`zoh_chunk`):
        the same instants, and the same numbers, as :meth:`observe` and :meth:`step` driven from
        Python.

        Parameters
        ----------
        instant : numba dispatcher
            :func:`snakectl.sim.instant.control_instant`.
        loop : tuple
            The ``LOOP`` record (:mod:`snakectl.control.loop`) of the chunk.
        j, j1 : int
            First row to run, and the end of the rows.

        Returns
        -------
        j_next : int
            Rows recorded (the next to run).
        code : Status
            Why the kernel returned; a hold's own failure is also turned into a stop here.
        stop : Stop or None
            The plant's stop (a singular shape inside a hold, a non-finite state), else None.
        """
        dt = loop[5][0]
        geo = np.array([self.gamma, self.max_phi_step, self.link_length, dt])
        clock = np.array([self.time])
        j_new, code = _ZOH_CHUNK(j, j1, self._state, geo, clock, instant, loop)
        self.time = float(clock[0])
        code = Status(code)
        if code in (Status.SINGULAR_IN_HOLD, Status.NON_FINITE_STATE):
            exc = self._error(code, dt)
            return j_new, code, Stop(exc.reason, str(exc))
        return j_new, code, None


register(
    "plant",
    "kinematic",
    KinematicPlantSpec,
    KinematicPlant.from_spec,
    summary="the exact kinematic model (9)-(10)",
)

__all__ = ["DET_FLOOR", "KinematicPlant", "KinematicPlantSpec", "integrate_hold", "pose_rate"]
