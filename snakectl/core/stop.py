"""Why a run ended before its duration: one vocabulary for every loop and plant.

The values are what ``summary.json`` says under ``stop_reason``.
"""

from __future__ import annotations

from enum import IntEnum, StrEnum
from typing import NamedTuple


class StopReason(StrEnum):
    """Machine-readable causes of an early stop."""

    #: A joint came within ``stop.singular_margin`` of +-pi, or the joints of each other.
    NEAR_SINGULAR_SHAPE = "near_singular_shape"
    #: The shape path of a hold met a singular shape (det A_phi = 0) inside the kinematic plant.
    SINGULAR_SHAPE = "singular_shape"
    #: The controller returned a non-finite command, or the closed-loop state became non-finite.
    NON_FINITE = "non_finite"
    #: A segment of the physical snake tilted past ``plant.tilt_limit_rad``.
    TIPPED_OVER = "tipped_over"
    #: The physics simulation became non-finite.
    PHYSICS_UNSTABLE = "physics_unstable"
    #: MuJoCo raised a warning (the run's numbers are no longer trustworthy).
    MUJOCO_WARNING = "mujoco_warning"
    #: Ctrl-C (SIGINT).
    INTERRUPTED = "interrupted"
    #: SIGTERM (e.g. ``kill``, a job scheduler's time limit).
    TERMINATED = "terminated"


class Status(IntEnum):
    """What a compiled loop's kernel returns with the instants it ran: the one vocabulary of every
    kernel (the zero-order-hold loops of both plants, the continuous loop, an instant alone).

    The stops found on a sample (its shape, its command) keep that sample; those found inside a
    hold (or an RK4 step) keep the sample the hold started from.
    """

    #: Go on: the instants asked for ran (or, from an instant alone, hold its command).
    OK = 0
    #: The run's last instant: recorded, and nothing to hold after it.
    END = 1
    #: On the sample: a joint within ``stop.singular_margin`` of +-pi, or the joints of each other.
    NEAR_SINGULAR = 2
    #: On the sample: the command is not finite.
    NON_FINITE_COMMAND = 3
    #: Inside the hold: the shape path met a singular shape (det A_phi = 0).
    SINGULAR_IN_HOLD = 4
    #: Inside the hold: the plant's state (or the closed loop's) became non-finite.
    NON_FINITE_STATE = 5
    #: Inside the hold: a segment of the physical snake tilted past its limit.
    TIPPED = 6
    #: Inside the hold: the physics slip log's block is full (grow it and go on).
    LOG_FULL = 7


class Stop(NamedTuple):
    """A run's early end: the reason and a sentence saying where and why."""

    reason: StopReason
    message: str


def near_singular_stop(phi1: float, phi2: float, margin: float, t: float) -> Stop:
    """The stop of a shape within ``margin`` (rad) of a singularity at time t (s)."""
    return Stop(
        StopReason.NEAR_SINGULAR_SHAPE,
        f"the shape phi=({phi1:.4f}, {phi2:.4f}) rad came within {margin} rad of a singularity "
        f"at t = {t:.4f} s",
    )


def non_finite_stop(t: float) -> Stop:
    """The stop of a non-finite command or closed-loop state at time t (s)."""
    return Stop(StopReason.NON_FINITE, f"the controller returned a non-finite command at t = {t:.4f} s")


def interrupted_stop(t: float) -> Stop:
    """The stop of a Ctrl-C at time t (s)."""
    return Stop(StopReason.INTERRUPTED, f"interrupted by the user at t = {t:.4f} s")


__all__ = ["Status", "Stop", "StopReason", "interrupted_stop", "near_singular_stop", "non_finite_stop"]
