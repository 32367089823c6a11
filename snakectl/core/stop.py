"""Why a run ended before its duration: one vocabulary for every loop and plant.

The values are what ``summary.json`` says under ``stop_reason``.
"""

from __future__ import annotations

from enum import StrEnum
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


__all__ = ["Stop", "StopReason", "interrupted_stop", "near_singular_stop", "non_finite_stop"]
