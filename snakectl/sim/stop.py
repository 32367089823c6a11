"""When and why a run stops early: the settings (``stop:``), the reasons, the one near-singular
check.

The shape test itself, :func:`snakectl.kinematics.snake.near_singular`, is a property of the
snake's kinematics and is compiled, so that the plants' compiled loops share it; the stop
reasons and their messages are :mod:`snakectl.core.stop`'s.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from snakectl.core.spec import Spec
from snakectl.core.stop import Stop, StopReason, interrupted_stop, near_singular_stop, non_finite_stop
from snakectl.kinematics.snake import near_singular


class StopSpec(Spec):
    """When a run gives up."""

    singular_margin: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.02
    """The run stops when a joint comes within this of +-pi or the joints within this of each other, rad (0 <
    x < 1).
    """


def shape_stop(phi, margin: float, t: float) -> Stop | None:
    """The stop of a shape phi (rad) within ``margin`` (rad) of a singularity at t (s), or None."""
    if near_singular(phi[0], phi[1], margin):
        return near_singular_stop(float(phi[0]), float(phi[1]), margin, t)
    return None


__all__ = [
    "Stop",
    "StopReason",
    "StopSpec",
    "interrupted_stop",
    "near_singular",
    "near_singular_stop",
    "non_finite_stop",
    "shape_stop",
]
