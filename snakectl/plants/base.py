"""The interface every plant implements.

A plant holds the snake's physical state. The loop asks it for a measurement, computes a
joint-rate command, and asks the plant to hold that command for one control period. The
measurement is a flat vector (layout :data:`STATE_FIELDS`) so that a loop at kilohertz rates
does not allocate per step; the plant never knows which controller drives it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

#: Layout of a plant measurement.
STATE_FIELDS = (
    ("g", 3),  # pose of R_c: x m, y m, theta rad (theta continuous, not wrapped)
    ("phi", 2),  # joint angles, rad
    ("phi_dot", 2),  # joint rates, rad/s
)
STATE_SIZE = sum(n for _, n in STATE_FIELDS)


class PlantError(RuntimeError):
    """The plant cannot go on (singular shape, non-finite state, physics failure).

    Attributes
    ----------
    reason : str
        A short machine-readable cause, e.g. ``"singular_shape"``.
    """

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


class Plant(Protocol):
    """What the loop needs of a plant."""

    #: Short name written in summaries, e.g. ``"kinematic"``.
    name: str

    def reset(self, g0: np.ndarray, phi0: np.ndarray) -> None:
        """Put the snake at pose g0 (m, m, rad) with shape phi0 (rad), at rest."""
        ...

    def observe(self, out: np.ndarray) -> None:
        """Write the current measurement into ``out`` (shape (STATE_SIZE,))."""
        ...

    def step(self, phi_dot_cmd: np.ndarray, dt: float) -> None:
        """Hold the joint-rate command (rad/s, shape (2,)) for dt seconds.

        Raises
        ------
        PlantError
            If the plant cannot continue.
        """
        ...
