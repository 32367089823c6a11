"""The joints over the whole run: how far the shape went (and how near the singular phi1 = phi2)
and the largest joint-rate command."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from snakectl.analysis.metrics.base import MetricSpec, MetricTerm
from snakectl.core.registry import register


class JointsSpec(MetricSpec):
    """Extrema of the joint angles and of the joint-rate command."""

    type: Literal["joints"] = "joints"
    """``joints``: ``phi_abs_max_rad``, ``phi_gap_min_rad``, ``phi_dot_abs_max_rad_s``."""

    keys: ClassVar[tuple[str, ...]] = ("phi_abs_max_rad", "phi_gap_min_rad", "phi_dot_abs_max_rad_s")


class Joints(MetricTerm):
    """The largest |phi_i| (rad), the smallest |phi1 - phi2| (rad: the distance to the singular
    shape) and the largest |phi_dot_cmd| (rad/s; None if no command was finite)."""

    def __init__(self, spec: JointsSpec | None = None, context=None):
        self._phi_abs_max = -np.inf
        self._phi_gap_min = np.inf
        self._phid_max = None

    def add(self, chunk) -> None:
        phi, phid = chunk.phi, chunk.command
        self._phi_abs_max = max(self._phi_abs_max, float(np.abs(phi).max()))
        self._phi_gap_min = min(self._phi_gap_min, float(np.abs(phi[:, 0] - phi[:, 1]).min()))
        if np.any(np.isfinite(phid)):
            mx = float(np.nanmax(np.abs(phid)))
            self._phid_max = mx if self._phid_max is None else max(self._phid_max, mx)

    def result(self) -> dict:
        return {
            "phi_abs_max_rad": self._phi_abs_max,
            "phi_gap_min_rad": self._phi_gap_min,
            "phi_dot_abs_max_rad_s": self._phid_max,
        }


register("metric", "joints", JointsSpec, Joints, summary="extrema of the joint angles and the rate command")

__all__ = ["Joints", "JointsSpec"]
