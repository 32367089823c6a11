"""What the loops need of a controller: the :class:`Controller` protocol and its signal layout.

At every control instant a loop hands the controller an :class:`Observation` (time, measured
pose, shape and rates, and the reference at that instant) and holds the joint-rate command it
returns for one period. The controller returns one flat vector, its :class:`Signals` layout:
the command ``phi_dot_cmd`` (rad/s) first, then the named diagnostics the controller declares
(the TF law: v, omega, z, f, xi, alpha; an open-loop gait: its desired shape). The loops store
every sample of it; metrics, figures and recordings read the diagnostics by name.

A controller may offer a compiled form (:class:`CompiledController`): a numba kernel with the
same inputs and output, which a plant's compiled loop calls at every control instant without
returning to Python. The Python :meth:`Controller.command` of such a controller calls the same
kernel, so both paths give the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numba import types

from snakectl.control.loop import ERROR, STEP, as_kernel, no_error

_VEC = types.float64[::1]
#: Signature of :attr:`ContinuousForm.rhs`: (x, g_r, v_r, eta_r, eta_r_dot, params, out, dx).
CONTINUOUS_RHS = types.void(_VEC, _VEC, _VEC, _VEC, _VEC, _VEC, _VEC, _VEC)
#: Signature of :attr:`ContinuousForm.project`: (x,).
CONTINUOUS_PROJECT = types.void(_VEC)

#: The command every controller returns first: the two joint rates, rad/s.
COMMAND = ("phi_dot_cmd", 2, "rad/s")
#: Where the command sits in every controller's output vector (first, by :meth:`Signals.of_controller`).
CMD = 0


@dataclass(frozen=True)
class Signals:
    """A named layout of a flat vector: ``(name, size, unit)`` per block, in order.

    Attributes
    ----------
    fields : tuple of (str, int, str)
    """

    fields: tuple[tuple[str, int, str], ...]

    @classmethod
    def of_controller(cls, diagnostics) -> Signals:
        """The command followed by the given diagnostic blocks."""
        return cls((COMMAND, *tuple(diagnostics)))

    @property
    def size(self) -> int:
        """Total width."""
        return sum(n for _, n, _ in self.fields)

    @property
    def names(self) -> tuple[str, ...]:
        """Block names, in order."""
        return tuple(name for name, _, _ in self.fields)

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def slice(self, name: str) -> slice:
        """The columns of a block."""
        i = 0
        for f, n, _ in self.fields:
            if f == name:
                return slice(i, i + n)
            i += n
        raise KeyError(f"no signal named {name!r}; signals: {self.names}")

    def unit(self, name: str) -> str:
        """The unit of a block."""
        return next(u for f, _, u in self.fields if f == name)


class Observation(NamedTuple):
    """What a controller sees at one control instant.

    Attributes
    ----------
    t : float
        Time, s.
    g : ndarray, shape (3,)
        Measured pose of R_c (x m, y m, theta rad).
    phi : ndarray, shape (2,)
        Measured joint angles, rad.
    phi_dot : ndarray, shape (2,)
        Measured joint rates, rad/s.
    g_r : ndarray, shape (3,)
        Reference pose (m, m, rad).
    v_r : ndarray, shape (3,)
        Reference body velocity (m/s, m/s, rad/s).
    eta_r, eta_r_dot : ndarray, shape (2,)
        Reference shape and its rate (1/s).
    """

    t: float
    g: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    g_r: np.ndarray
    v_r: np.ndarray
    eta_r: np.ndarray
    eta_r_dot: np.ndarray


@dataclass(frozen=True)
class CompiledController:
    """A controller as a numba kernel, for compiled loops.

    Attributes
    ----------
    step : numba dispatcher
        ``step(t, meas, g_r, v_r, eta_r, eta_r_dot, params, state, dt, out)``: ``meas`` is the
        plant measurement (layout :data:`snakectl.plants.base.STATE_FIELDS`), ``out`` the
        output vector (layout :attr:`Controller.signals`), written in place; ``state`` is the
        controller's state, moved in place to ``t + dt``.
    params : ndarray
        Constant parameters the kernel reads.
    state : ndarray
        The controller's state; the same array the Python object uses.
    rate_slots : ndarray of int64
        The entries of ``params`` that are rates (gains, 1/s): on a clock whose slow-down varies,
        the loop sets ``params[rate_slots] = rate_base / ratio`` at every instant (the sample's
        :attr:`~snakectl.reference.table.ReferenceSamples.ratio`). Empty: none.
    rate_base : ndarray
        Their values at ratio 1 (the controller's spec).
    error : numba dispatcher, optional
        ``error(meas, g_r, eta_r, params, state, y, z_out)``: the tracking error z of a
        measurement at the instant's state (what :meth:`Controller.error` computes before the
        command), called after ``step`` with the instant's output ``y``, for a loop whose
        controller reads a perturbed measurement; None: the controller has none.

    ``step`` and ``error`` are compiled for the signatures of :mod:`snakectl.control.loop`
    (``STEP``, ``ERROR``) on construction, if they were not already: the compiled loops take them
    as first-class functions and stay cached on disk.
    """

    step: Callable
    params: np.ndarray
    state: np.ndarray
    rate_slots: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    rate_base: np.ndarray = field(default_factory=lambda: np.empty(0))
    error: Callable | None = None

    def __post_init__(self):
        object.__setattr__(self, "step", as_kernel(self.step, STEP))
        if self.error is not None:
            object.__setattr__(self, "error", as_kernel(self.error, ERROR))
        _require_vector("params", self.params)
        _require_vector("state", self.state)

    def law(self) -> tuple:
        """The ``LAW`` record of :mod:`snakectl.control.loop` (its arrays, not copies)."""
        return (
            self.step,
            no_error if self.error is None else self.error,
            self.params,
            self.state,
            np.ascontiguousarray(self.rate_slots, dtype=np.int64),
            np.ascontiguousarray(self.rate_base, dtype=float),
        )


@dataclass(frozen=True)
class ContinuousForm:
    """A controller's closed loop with the kinematic model as one ODE, for continuous-time runs.

    Attributes
    ----------
    rhs : numba dispatcher
        ``rhs(x, g_r, v_r, eta_r, eta_r_dot, params, out, dx)``: the rate ``dx`` of the closed
        loop state ``x = (g (3), phi (2), controller state)``; ``out`` receives the output
        vector (layout :attr:`Controller.signals`). Compiled for :data:`CONTINUOUS_RHS` (e.g.
        with :func:`snakectl.lie.jit.jit_signature`), so that the integrator takes it as a
        first-class function and stays cached.
    project : numba dispatcher
        ``project(x)``: pulls x back onto the state's manifold after a step, in place; compiled
        for :data:`CONTINUOUS_PROJECT`.
    params : ndarray
    state : ndarray
        The controller's state at t = 0 (after :meth:`Controller.reset`).
    rate_slots, rate_base : ndarray
        As for :class:`CompiledController`: set at every stage from the stage's ratio.
    error : numba dispatcher, optional
        As for :class:`CompiledController` (``out`` of ``rhs`` as its ``y``): the true state's
        z of a perturbed continuous-time run.
    geometry : (float, float), optional
        (gamma* rad, L m) of the snake that ``rhs`` takes for the plant's part of the loop; a loop
        on a plant of another geometry (a model mismatch) integrates the plant's true kinematics
        instead. None: the controller has no model of the snake.
    """

    rhs: Callable
    project: Callable
    params: np.ndarray
    state: np.ndarray
    rate_slots: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    rate_base: np.ndarray = field(default_factory=lambda: np.empty(0))
    error: Callable | None = None
    geometry: tuple[float, float] | None = None

    def __post_init__(self):
        if self.error is not None:
            object.__setattr__(self, "error", as_kernel(self.error, ERROR))
        _require_vector("params", self.params)
        object.__setattr__(self, "state", np.ascontiguousarray(self.state, dtype=float).reshape(-1))
        object.__setattr__(self, "rate_slots", np.ascontiguousarray(self.rate_slots, dtype=np.int64))
        object.__setattr__(self, "rate_base", np.ascontiguousarray(self.rate_base, dtype=float))


def _require_vector(name: str, a) -> None:
    """Refuse an array a compiled loop would misread: the loops change these in place (a copy
    would not be the controller's), and call their kernels through entry points that do not
    check dtype, dimensions or layout (:func:`snakectl.lie.jit.entry_point`)."""
    ok = isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1 and a.flags.c_contiguous
    if not ok:
        got = f"{a.dtype} array of shape {a.shape}" if isinstance(a, np.ndarray) else type(a).__name__
        raise TypeError(f"a compiled form's {name} must be a C-contiguous 1-D float64 array, got {got}")


@runtime_checkable
class Controller(Protocol):
    """The interface every controller implements (:class:`ControllerBase` gives the defaults of
    the optional methods)."""

    #: Short name written in summaries, e.g. ``"tf"``.
    name: str
    #: Layout of the vector :meth:`command` returns (command first, then diagnostics).
    signals: Signals

    def reset(self, obs: Observation) -> dict:
        """Initialise the controller's state at the first instant; returns facts for the summary
        (``summary.json`` ``initial``), e.g. how the internal state was chosen."""
        ...

    def command(self, obs: Observation, dt: float) -> np.ndarray:
        """The output vector at ``obs.t``: the joint-rate command to hold over ``[t, t + dt)``
        (rad/s) and the diagnostics; the controller's state moves to ``t + dt``. The array may
        be reused by the next call."""
        ...

    def error(self, obs: Observation) -> np.ndarray | None:
        """The tracking error z the controller would compute from ``obs`` at its current state,
        the state unchanged (called before :meth:`command` of the same instant), or None for a
        controller without one. A loop whose controller reads perturbed measurements evaluates
        it on the true state: the run's metrics are the true snake's."""
        ...

    def compiled(self) -> CompiledController | None:
        """The compiled form, or None for a controller that runs in Python only."""
        ...

    def continuous(self) -> ContinuousForm | None:
        """The closed loop as an ODE, or None for a controller that only runs under a hold."""
        ...

    def series(self, diagnostics: dict, eta_r: np.ndarray) -> dict:
        """Further named time series derived from recorded diagnostics (for the time-series
        file and the recording), e.g. the TF's transversality margins along the run."""
        ...


class ControllerBase:
    """A convenient base: subclasses set ``name`` and ``signals`` and write :meth:`command`
    (and :meth:`reset` if they have a state); the optional capabilities default to none."""

    name = "controller"
    signals = Signals.of_controller(())

    def reset(self, obs: Observation) -> dict:
        return {}

    def command(self, obs: Observation, dt: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def error(self, obs: Observation) -> np.ndarray | None:
        return None

    def compiled(self) -> CompiledController | None:
        return None

    def continuous(self) -> ContinuousForm | None:
        return None

    def series(self, diagnostics: dict, eta_r: np.ndarray) -> dict:
        return {}


__all__ = [
    "CMD",
    "COMMAND",
    "CONTINUOUS_PROJECT",
    "CONTINUOUS_RHS",
    "CompiledController",
    "ContinuousForm",
    "Controller",
    "ControllerBase",
    "Observation",
    "Signals",
]
