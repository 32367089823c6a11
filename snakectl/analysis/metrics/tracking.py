"""The tracking errors over the whole run: ||z|| (its largest and final value) and the world-frame
errors of position and heading (:func:`~snakectl.analysis.metrics.base.position_error`)."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from snakectl.analysis.metrics.base import MetricSpec, MetricTerm, heading_error, position_error
from snakectl.core.registry import register


class ZNormSpec(MetricSpec):
    """The largest and the final ||z|| of the run."""

    type: Literal["z_norm"] = "z_norm"
    """``z_norm``: ``z_norm_max``, ``z_norm_final`` (None without an error z)."""

    keys: ClassVar[tuple[str, ...]] = ("z_norm_max", "z_norm_final")
    needs: ClassVar[frozenset[str]] = frozenset({"z"})


class ZNorm(MetricTerm):
    """``z_norm_max`` and ``z_norm_final``, over the samples where ||z|| is finite (-); both None
    for a controller without an error z."""

    def __init__(self, spec: ZNormSpec | None = None, context=None):
        self._max = None
        self._final = None

    def add(self, chunk) -> None:
        zn = chunk.z_norm
        if zn is None:
            return
        finite = np.isfinite(zn)
        if np.any(finite):
            zf = zn[finite]
            self._max = float(zf.max()) if self._max is None else max(self._max, float(zf.max()))
            self._final = float(zf[-1])

    def result(self) -> dict:
        return {"z_norm_max": self._max, "z_norm_final": self._final}


class PoseErrorSpec(MetricSpec):
    """The world-frame errors of position and heading."""

    type: Literal["pose_error"] = "pose_error"
    """``pose_error``: ``position_error_max_m``, ``position_error_final_m``, ``heading_error_max_rad``."""

    keys: ClassVar[tuple[str, ...]] = (
        "position_error_max_m",
        "position_error_final_m",
        "heading_error_max_rad",
    )


class PoseError(MetricTerm):
    """The largest and the final |P_c - origin of g_r| (m) and the largest |theta - theta_r| (rad)."""

    def __init__(self, spec: PoseErrorSpec | None = None, context=None):
        self._pos_max = -np.inf
        self._pos_final = None
        self._head_max = -np.inf

    def add(self, chunk) -> None:
        pos = position_error(chunk)
        head = np.abs(heading_error(chunk))
        self._pos_max = max(self._pos_max, float(pos.max()))
        self._pos_final = float(pos[-1])
        self._head_max = max(self._head_max, float(head.max()))

    def result(self) -> dict:
        return {
            "position_error_max_m": self._pos_max,
            "position_error_final_m": self._pos_final,
            "heading_error_max_rad": self._head_max,
        }


register("metric", "z_norm", ZNormSpec, ZNorm, summary="the largest and the final ||z||")
register(
    "metric", "pose_error", PoseErrorSpec, PoseError, summary="the world-frame errors of position and heading"
)

__all__ = ["PoseError", "PoseErrorSpec", "ZNorm", "ZNormSpec"]
