"""Checks of a run's summary against the bounds its scenario declares under ``expect:``.

Each bound names a metric by its dotted path in ``summary.json`` (``completed``,
``metrics.z_norm_max``, ``metrics.slip.worst_wheel_lateral_rms_pct``; a bare name is looked up
under ``metrics``), optionally inside a window (the index of a row of the reference table) or
at a breakpoint (the index of a row boundary: 0 is the start of row 1), and gives ``min``,
``max`` or ``equals``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Violation:
    """A bound a run did not meet.

    Attributes
    ----------
    where : str
        The metric (with its window or breakpoint).
    message : str
        What was measured against what was expected.
    """

    where: str
    message: str


def _lookup(summary: dict, path: str):
    node = summary if path.split(".")[0] in summary else summary.get("metrics", {})
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(path)
        node = node[part]
    return node


def check_expectations(summary: dict, expect) -> list[Violation]:
    """Evaluate every bound; return the violations (empty when the run meets them all).

    Parameters
    ----------
    summary : dict
        A run's summary.
    expect : sequence of ExpectSpec
        The scenario's bounds.
    """
    out = []
    for e in expect:
        where = e.metric
        try:
            if e.window is not None:
                where = f"{e.metric} in window {e.window}"
                rows = summary["metrics"]["windows"]
                value = rows[e.window][e.metric]
            elif e.breakpoint is not None:
                where = f"{e.metric} at breakpoint {e.breakpoint}"
                value = summary["metrics"]["breakpoints"][e.breakpoint][e.metric]
            else:
                value = _lookup(summary, e.metric)
        except (KeyError, IndexError):
            out.append(
                Violation(where, "this metric is not in the summary (the run may have stopped early).")
            )
            continue
        if e.equals is not None and value != e.equals:
            out.append(Violation(where, f"is {value!r}, expected {e.equals!r}."))
        if e.min is not None and (value is None or not value >= e.min):
            out.append(Violation(where, f"is {value!r}, below the bound min = {e.min}."))
        if e.max is not None and (value is None or not value <= e.max):
            out.append(Violation(where, f"is {value!r}, above the bound max = {e.max}."))
    return out


__all__ = ["Violation", "check_expectations"]
