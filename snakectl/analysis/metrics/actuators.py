"""What the actuators did: the applied joint rates of a run whose commands pass through a
perturbation channel (their extrema and slew, against the limits of ``perturbations.actuator``),
and the command statistics of a physical plant with a rate limit (its ``metrics.slip.actuators``
block)."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from snakectl.analysis.metrics.base import MetricContext, MetricSpec, MetricTerm
from snakectl.core.registry import register


class AppliedRatesSpec(MetricSpec):
    """Extrema of the joint rates the actuators held (a perturbed run)."""

    type: Literal["applied_rates"] = "applied_rates"
    """``applied_rates``: ``phi_dot_applied_abs_max_rad_s``, ``phi_dot_applied_slew_max_rad_s2``."""

    keys: ClassVar[tuple[str, ...]] = ("phi_dot_applied_abs_max_rad_s", "phi_dot_applied_slew_max_rad_s2")
    needs: ClassVar[frozenset[str]] = frozenset({"applied"})


class AppliedRates(MetricTerm):
    """The largest |applied joint rate| (rad/s) and its largest change per second (rad/s^2), over
    the samples where every applied rate is finite; no keys unless a chunk was perturbed."""

    def __init__(self, spec: AppliedRatesSpec | None = None, context: MetricContext | None = None):
        self._dt = None if context is None else context.dt
        self._perturbed = False
        self._u_abs_max = 0.0
        self._u_slew_max = 0.0
        self._u_last = None  # (t, applied) of the previous sample, for the slew across chunks

    def add(self, chunk) -> None:
        if chunk.perturbed is None:
            return
        self._perturbed = True
        t, u = chunk.t, chunk.applied
        ok = np.all(np.isfinite(u), axis=1)
        if not np.any(ok):
            return
        t, u = t[ok], u[ok]
        self._u_abs_max = max(self._u_abs_max, float(np.abs(u).max()))
        if self._u_last is not None:
            t = np.concatenate([[self._u_last[0]], t])
            u = np.concatenate([self._u_last[1][None, :], u])
        if t.size > 1:
            # per control period: the slew limit bounds |u_k - u_{k-1}| by limit x dt, and t_k - t_{k-1}
            # read off the time axis k dt may differ from dt in the last bit
            step = np.diff(t)[:, None] if self._dt is None else self._dt
            rate = np.abs(np.diff(u, axis=0)) / step
            self._u_slew_max = max(self._u_slew_max, float(rate.max()))
        self._u_last = (float(t[-1]), u[-1].copy())

    def result(self) -> dict:
        if not self._perturbed:  # the actuators held the commands: the joints term has them
            return {}
        return {
            "phi_dot_applied_abs_max_rad_s": self._u_abs_max,
            "phi_dot_applied_slew_max_rad_s2": self._u_slew_max,
        }


class CommandStatsSpec(MetricSpec):
    """The command statistics of a physical plant's actuators (``metrics.slip.actuators``)."""

    type: Literal["command_stats"] = "command_stats"
    """``command_stats``: ``command_saturated_fraction``, ``rate_tracking_error_rms_rad_s``, read
    by the slip validation into ``metrics.slip.actuators``."""

    needs: ClassVar[frozenset[str]] = frozenset({"slip"})


class CommandStats(MetricTerm):
    """The share of control instants with a joint-rate command at the limit (-), and the RMS of
    measured minus applied joint rate, rad/s (None if none was finite)."""

    def __init__(self, spec: CommandStatsSpec | None, context: MetricContext):
        self.ctrl_limit = context.ctrl_limit
        self._n = 0
        self._saturated = 0
        self._rate_sq = 0.0
        self._rate_count = 0

    def add(self, chunk) -> None:
        applied = chunk.applied  # what the actuators held: the command, unless perturbed
        self._saturated += int(np.count_nonzero(np.any(np.abs(applied) >= self.ctrl_limit, axis=1)))
        sq = (chunk.phi_dot - applied) ** 2
        ok = ~np.isnan(sq)
        self._rate_sq += float(np.sum(sq[ok]))
        self._rate_count += int(np.count_nonzero(ok))
        self._n += chunk.t.size

    def result(self) -> dict:
        return {
            "command_saturated_fraction": self._saturated / self._n,
            "rate_tracking_error_rms_rad_s": float(np.sqrt(self._rate_sq / self._rate_count))
            if self._rate_count
            else None,
        }


def command_stats_term(spec: CommandStatsSpec, context: MetricContext) -> CommandStats | None:
    """The term of a plant with a joint-rate command limit (None without)."""
    return CommandStats(spec, context) if context.ctrl_limit is not None else None


register(
    "metric",
    "applied_rates",
    AppliedRatesSpec,
    AppliedRates,
    summary="extrema of the applied joint rates and of their slew",
)
register(
    "metric",
    "command_stats",
    CommandStatsSpec,
    command_stats_term,
    summary="commands at the limit and the rate-tracking RMS of a physical plant",
)

__all__ = ["AppliedRates", "AppliedRatesSpec", "CommandStats", "CommandStatsSpec", "command_stats_term"]
