"""Loops: the zero-order-hold loop (:mod:`~snakectl.sim.zoh`), the continuous-time closed loop
(:mod:`~snakectl.sim.continuous`), what a run produced (:mod:`~snakectl.sim.result`) and why it
stopped (:mod:`~snakectl.sim.stop`). A loop knows the Plant and Controller interfaces, never a
particular plant or controller."""

from snakectl.sim.result import RunResult
from snakectl.sim.run import CONTROL_MODES, initial_observation, simulate
from snakectl.sim.stop import StopReason, StopSpec

__all__ = ["CONTROL_MODES", "RunResult", "StopReason", "StopSpec", "initial_observation", "simulate"]
