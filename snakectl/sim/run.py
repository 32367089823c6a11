"""One entry to the loops: a reset plant, a controller and a reference in, a run out."""

from __future__ import annotations

from snakectl.control.base import Controller
from snakectl.plants.base import M_G, M_PHI, Plant
from snakectl.reference.clock import ClockedReference
from snakectl.reference.table import Reference
from snakectl.sim.channel import Channel
from snakectl.sim.continuous import continuous_problem, run_continuous
from snakectl.sim.result import RunResult
from snakectl.sim.stop import StopSpec
from snakectl.sim.zoh import initial_observation, run_zoh

#: ``zoh``: the command held over each control period; ``continuous``: the closed loop as one
#: ODE integrated by RK4 (a controller with a continuous form, on the kinematic model).
CONTROL_MODES = ("zoh", "continuous")


def simulate(
    plant: Plant,
    controller: Controller,
    reference: Reference,
    dt: float,
    n_steps: int,
    mode: str = "zoh",
    stop: StopSpec | None = None,
    progress=None,
    compiled: bool = True,
    record_stride: int = 1,
    on_chunk=None,
    channel: Channel | None = None,
) -> tuple[RunResult, dict]:
    """Reset the controller on the plant's state at t = 0 and run the loop.

    Parameters
    ----------
    plant : Plant
        Already reset (:meth:`~snakectl.plants.base.Plant.reset`).
    controller : Controller
        Not yet reset: its state is initialised here from the first observation.
    reference : Reference or ClockedReference
        On a clock whose slow-down varies (a per-row time scale), every sample carries the ratio
        the controller's gains are divided by (its ``rescale_time``; compiled loops: the
        ``rate_slots`` of its compiled form).
    dt : float
        Control period (``zoh``) or RK4 step (``continuous``), s.
    n_steps : int
        Control instants, t = 0 .. (n_steps - 1) dt.
    mode : {"zoh", "continuous"}
    stop : StopSpec, optional
    progress : callable, optional
        ``progress(k, n)``.
    compiled : bool
        ``zoh``: use the plant's compiled loop when plant and controller offer one (the same
        numbers as the Python loop, faster).
    record_stride : int
        Keep every ``record_stride``-th control sample and the last (1, the default: all).
    on_chunk : callable, optional
        ``on_chunk(k0, chunk)`` with each chunk of the run at the full control rate, in order
        (:mod:`snakectl.sim.record`): how a long run is analysed without holding it.
    channel : Channel, optional
        Sensors, delays and actuator limits between plant and controller, started here on the
        plant's state at t = 0. ``continuous``: stateless stages only (noise, bias, quantisation,
        a rate limit), each sampled at the step's control instant and held over its RK4 stages; a
        controller whose model of the snake is not the plant's (a model mismatch) is integrated
        against the plant's true kinematics.

    Returns
    -------
    result : RunResult
        The kept samples.
    initial : dict
        The initial state (``g0``, ``phi0``) and what the controller's reset reported.
    """
    if mode not in CONTROL_MODES:
        raise ValueError(f"mode must be one of {CONTROL_MODES}, got {mode!r}")
    if channel is not None and mode == "continuous" and (why := continuous_problem(channel)):
        raise ValueError(
            f"the channel's stage {why} has a state that moves once per control period; "
            "a continuous-time loop has none"
        )
    obs, meas = initial_observation(plant, reference, channel)
    initial = {
        "g0": meas[M_G : M_G + 3].tolist(),
        "phi0": meas[M_PHI : M_PHI + 2].tolist(),
        **controller.reset(obs),
    }
    if isinstance(reference, ClockedReference) and not hasattr(controller, "rescale_time"):
        raise ValueError(f"the {controller.name} controller cannot change its time scale during a run")
    if channel is not None:
        initial["g0_measured"] = obs.g.tolist()
        initial["phi0_measured"] = obs.phi.tolist()
    common = {
        "stop": stop,
        "progress": progress,
        "record_stride": record_stride,
        "on_chunk": on_chunk,
        "channel": channel,
    }
    if mode == "continuous":
        form = controller.continuous()
        if form is None:
            raise ValueError(f"the {controller.name} controller has no continuous-time form")
        # the plant starts from its true state; the controller was reset on what it read (obs)
        g0, phi0 = meas[M_G : M_G + 3].copy(), meas[M_PHI : M_PHI + 2].copy()
        loop = (reference, form, controller.signals, g0, phi0, dt, n_steps)
        result = run_continuous(*loop, plant_geometry=_geometry(plant), **common)
    else:
        result = run_zoh(plant, controller, reference, dt, n_steps, compiled=compiled, **common)
    return result, initial


def _geometry(plant: Plant) -> tuple[float, float] | None:
    """(gamma* rad, L m) of a plant that states them (the kinematic model), or None."""
    gamma, length = getattr(plant, "gamma", None), getattr(plant, "link_length", None)
    return None if gamma is None or length is None else (float(gamma), float(length))


__all__ = ["CONTROL_MODES", "initial_observation", "simulate"]
