"""The controller's gains under a per-row time scale: rescaled, in place, where the slow-down
changes.

A row slowed down by s runs the unscaled closed loop on a clock s times slower: v_r / s, slopes
/ s^2, beta / s^2 in the reference and gains k / s in the law (in a driftless kinematic loop the
closed loop on the stretched clock is then exactly the unscaled one). The reference carries each
row's s (:meth:`~snakectl.reference.table.Reference.scale_changes`); a controller built for the
first row's s has its gains rescaled by s / s_first from the first control instant at or after
the start of each row whose s differs. The loops end their chunks there, so that compiled
kernels, which read the controller's parameters once per chunk, see the change on that instant.
"""

from __future__ import annotations

import bisect
import math


class GainSchedule:
    """Control instants at which the controller's time scale changes, and the ratios.

    Parameters
    ----------
    reference : Reference
        On the run's time axis, each row with its slow-down (``Segment.scale``).
    dt : float
        Control period (or RK4 step), s.
    rescale : callable
        ``rescale(ratio)``: the controller's :meth:`rescale_time` (ratio = s / s_first).
    """

    def __init__(self, reference, dt: float, rescale):
        s0 = reference.segments[0].scale
        self.instants: list[int] = []
        self.ratios: list[float] = []
        for t, s in reference.scale_changes():
            # the first instant at or after the row's start (a start on the grid, to rounding, is on it)
            self.instants.append(max(1, math.ceil(t / dt - 1e-9)))
            self.ratios.append(s / s0)
        self._rescale = rescale
        self._ratio = 1.0

    @classmethod
    def of(cls, reference, dt: float, controller) -> GainSchedule | None:
        """The schedule of a reference whose rows are not uniformly scaled, else None.

        Raises
        ------
        ValueError
            The controller cannot rescale its time (no ``rescale_time``).
        """
        if reference.uniformly_scaled:
            return None
        if not hasattr(controller, "rescale_time"):
            raise ValueError(f"the {controller.name} controller cannot change its time scale during a run")
        return cls(reference, dt, controller.rescale_time)

    def chunk_end(self, k0: int, k1: int) -> int:
        """``k1``, or the first change instant after ``k0`` if it comes before ``k1``."""
        i = bisect.bisect_right(self.instants, k0)
        return min(k1, self.instants[i]) if i < len(self.instants) else k1

    def apply(self, k0: int) -> None:
        """Set the controller's gains for a chunk starting at instant ``k0``."""
        i = bisect.bisect_right(self.instants, k0) - 1
        ratio = self.ratios[i] if i >= 0 else 1.0
        if ratio != self._ratio:
            self._rescale(ratio)
            self._ratio = ratio


__all__ = ["GainSchedule"]
