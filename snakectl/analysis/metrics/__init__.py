"""Summary metrics of a run, computed once here and recorded everywhere from here.

A metric is a term: a small online reducer (:class:`MetricTerm`: ``add(chunk)`` folded over the
run's chunks of control samples, ``result()`` its keys) with its settings model, registered like
a controller or a plant (``snakectl.register("metric", NAME, Spec, factory)``; the factory gets
the spec and a :class:`MetricContext` of the run and returns the term, or None where it does not
apply). :class:`OnlineMetrics` composes the registered terms that apply to a run into the
``metrics`` block of ``summary.json``, folding every control sample as the loop runs, so a long
run is summarised without being held in memory.

The built-in terms, one module per family, in the order of their keys in the block
(:data:`~.online.BUILTIN`):

* :mod:`~.tracking`: ``z_norm`` (``z_norm_max``, ``z_norm_final``), ``pose_error``
  (``position_error_max_m``, ``position_error_final_m``, ``heading_error_max_rad``);
* :mod:`~.joints`: ``joints`` (``phi_abs_max_rad``, ``phi_gap_min_rad``,
  ``phi_dot_abs_max_rad_s``);
* :mod:`~.windows`: ``windows`` (per row of the reference table);
* :mod:`~.breakpoints`: ``breakpoints`` (per row boundary);
* :mod:`~.pushes`: ``pushes`` (a run with ``perturbations.pushes``);
* :mod:`~.actuators`: ``applied_rates`` (a perturbed run), ``command_stats`` (a physical plant's
  command limit: read into ``metrics.slip.actuators``).

A term registered elsewhere (a plugin's) gets a block of its own, ``metrics.<name>``
(:mod:`~.online`). Errors are measured in the world frame: the position error is the distance
from P_c to the reference origin, m; the heading error is ``theta - theta_r`` folded into
(-pi, pi], rad.
"""

from __future__ import annotations

# each module registers its terms
from snakectl.analysis.metrics import actuators, breakpoints, joints, pushes, tracking, windows  # noqa: F401
from snakectl.analysis.metrics.base import (
    LineFit,
    MetricContext,
    MetricSpec,
    MetricTerm,
    heading_error,
    position_error,
)
from snakectl.analysis.metrics.breakpoints import breakpoint_jumps
from snakectl.analysis.metrics.online import (
    BUILTIN,
    MetricTermError,
    OnlineMetrics,
    is_builtin,
    metric_terms,
    registered_terms,
    reserved_names,
    summary_metrics,
)
from snakectl.analysis.metrics.windows import decay_rate

#: The earlier name of :class:`~.base.LineFit` (the tests fit with it).
_LineFit = LineFit

__all__ = [
    "BUILTIN",
    "LineFit",
    "MetricContext",
    "MetricSpec",
    "MetricTerm",
    "MetricTermError",
    "OnlineMetrics",
    "breakpoint_jumps",
    "decay_rate",
    "heading_error",
    "is_builtin",
    "metric_terms",
    "position_error",
    "registered_terms",
    "reserved_names",
    "summary_metrics",
]
