"""Checks of a run's summary against the bounds its scenario declares under ``expect:``.

Each bound names a metric by its dotted path in ``summary.json`` (``completed``,
``metrics.z_norm_max``, ``metrics.slip.worst_wheel_lateral_rms_pct``; a bare name is looked up
under ``metrics``), optionally inside a window (the index of a row of the reference table) or
at a breakpoint (the index of a row boundary: 0 is the start of row 1), and gives ``min``,
``max`` or ``equals``. The metrics a bound may name are those the registered metric terms declare
(:class:`snakectl.analysis.metrics.MetricSpec`): a built-in term's numbers under ``metrics``, a
plugin term's under ``metrics.<term>``.
"""

from __future__ import annotations

from dataclasses import dataclass

from snakectl.analysis.metrics import registered_terms, reserved_names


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


#: Summary keys a bound may name outside ``metrics``, by block (None: the top level).
SUMMARY_PATHS = {
    None: (
        "scenario",
        "plant",
        "controller",
        "controller_variant",
        "control_rate_hz",
        "control_mode",
        "seed",
        "duration_s",
        "duration_requested_s",
        "time_scale",
        "completed",
        "stop_reason",
        "stop_message",
        "stop_phase",
        "recording_id",
        "settings_sha256_12",
        "settings_sha256",
        "started_utc",
    ),
    "transversality_along_run": ("sample_rate_hz", "sigma_min_H_min", "tf_gap_min"),
    "reference_conditioning": (
        "blend_s",
        "blend_order",
        "g_r_position_deviation_max_m",
        "g_r_heading_deviation_max_rad",
    ),
    "timing": (
        "wall_s",
        "compile_or_load_s",
        "controller_timing",
        "controller_us_median",
        "controller_us_p99",
        "loop_us_per_control_step",
        "steps",
        "machine",
    ),
}
#: Summary blocks whose keys depend on the controller (``initial``: alpha0, z_norm0, ...): any
#: sub-key is accepted here and looked up by the run.
OPEN_BLOCKS = ("initial",)


def _builtin_numbers(*needs: str) -> tuple[str, ...]:
    """The numbers of the built-in metric terms that need exactly ``needs`` (``MetricSpec.needs``),
    in the order of the metrics block."""
    builtin, _ = registered_terms()
    return tuple(
        k
        for e in builtin
        if set(getattr(e.spec, "needs", ())) == set(needs)
        for k in getattr(e.spec, "keys", ())
    )


#: The ``metrics`` of every run, and those only a controller with an error z gives.
METRICS = _builtin_numbers()
Z_METRICS = _builtin_numbers("z")
#: The metrics of a run whose commands pass through a perturbation channel (what the actuators
#: held), and those of a run with pushes (recovery of ||z||: :class:`.metrics.OnlineMetrics`).
APPLIED_METRICS = _builtin_numbers("applied")
PUSH_METRICS = _builtin_numbers("pushes", "z")
#: What a metric term may need of a run (``MetricSpec.needs``), as a bound's problem says it.
NEEDS = {
    "z": "a controller with an error z",
    "pushes": "perturbations.pushes",
    "applied": "a perturbations block that acts on the commands",
    "slip": "a plant that keeps a slip log",
}
#: The metrics of a window (``window:``), those that need z, and those of a breakpoint (all need z).
WINDOW_METRICS = ("t0", "t1", "position_error_max_m")
Z_WINDOW_METRICS = ("z_norm_max", "z_norm_final", "z_decay_rate")
#: The slip of a window (plants with a slip log): :func:`snakectl.analysis.slip.window_slip`.
WINDOW_SLIP_METRICS = tuple(
    f"slip.{k}"
    for k in (
        "samples",
        "speed_rms_m_s",
        "worst_wheel_lateral_rms_m_s",
        "worst_wheel_lateral_rms_pct",
        "friction_use_max",
        "liftoff_fraction_max",
    )
)
BREAKPOINT_METRICS = ("t", "z_before", "z_after", "jump", "typical_step", "jump_ratio")
#: The keys of ``metrics.slip`` (plants with a slip log); their sub-keys are checked by the run.
SLIP_KEYS = (
    "samples",
    "speed_rms_m_s",
    "wheels",
    "axles",
    "worst_wheel_lateral_rms_pct",
    "worst_wheel_rolling_rms_pct",
    "lateral_rms_pct_all_wheels",
    "liftoff_fraction_max",
    "friction_use_max",
    "body_velocity_error_rms",
    "replay_drift",
    "actuators",
    "non_slip",
)


def expect_problem(
    e, *, has_z: bool, has_slip: bool, n_windows: int, has_applied: bool = False, has_pushes: bool = False
) -> tuple[str, str, str] | None:
    """Why a bound cannot be checked against the runs of its scenario, or None.

    Parameters
    ----------
    e : ExpectSpec
    has_z : bool
        The controller has an error z (the z metrics, windows' z metrics and breakpoints exist).
    has_slip : bool
        The plant keeps a slip log (``metrics.slip`` exists).
    n_windows : int
        Rows of the reference table (windows; breakpoints are one fewer). A run that ends
        before a row has no window for it, which ``check`` reports as a violation.
    has_applied : bool
        The run has a perturbation channel (:data:`APPLIED_METRICS` exist).
    has_pushes : bool
        The run has pushes (:data:`PUSH_METRICS` exist; they need z too).

    Returns
    -------
    tuple (sub-key, problem, fix) or None
        ``sub-key`` inside the entry (``metric``, ``window``, ...), or "" for the entry as a whole.
    """
    if e.min is None and e.max is None and e.equals is None:
        return (
            "",
            "the bound gives none of min, max and equals, so it can never fail.",
            "add min, max or equals.",
        )
    if e.min is not None and e.max is not None and e.min > e.max:
        return (
            "min",
            f"min = {e.min} is above max = {e.max}: no value can meet it.",
            "swap or correct the bounds.",
        )
    if e.window is not None and e.breakpoint is not None:
        return "", "the bound names both a window and a breakpoint.", "keep one of 'window' and 'breakpoint'."
    found = _stat_problem(e)
    if found is not None:
        return found
    if e.window is not None:
        names = (
            WINDOW_METRICS + (Z_WINDOW_METRICS if has_z else ()) + (WINDOW_SLIP_METRICS if has_slip else ())
        )
        if e.metric not in names:
            return (
                "metric",
                f"'{e.metric}' is not a metric of a window of this run.",
                f"use one of {', '.join(names)}.",
            )
        if e.window >= n_windows:
            return (
                "window",
                f"window {e.window} does not exist: the reference table has {n_windows} row(s).",
                f"give an index from 0 to {n_windows - 1}.",
            )
        return None
    if e.breakpoint is not None:
        if not has_z:
            return (
                "breakpoint",
                "breakpoints measure the change of z, and this controller has no z.",
                "remove it.",
            )
        if e.metric not in BREAKPOINT_METRICS:
            return (
                "metric",
                f"'{e.metric}' is not a metric of a breakpoint.",
                f"use one of {', '.join(BREAKPOINT_METRICS)}.",
            )
        if e.breakpoint >= n_windows - 1:
            return (
                "breakpoint",
                f"breakpoint {e.breakpoint} does not exist: the reference table has {n_windows - 1} row "
                "boundary(ies).",
                f"give an index from 0 to {n_windows - 2}."
                if n_windows > 1
                else "remove it (the table has one row).",
            )
        return None
    parts = e.metric.split(".")
    if parts[0] in SUMMARY_PATHS and len(parts) == 2 and parts[1] in SUMMARY_PATHS[parts[0]]:
        return None
    if len(parts) == 1 and parts[0] in SUMMARY_PATHS[None]:
        return None
    if parts[0] in OPEN_BLOCKS and len(parts) > 1:
        return None
    inner = parts[1:] if parts[0] == "metrics" else parts
    _, others = registered_terms()
    reserved = reserved_names()  # a plugin's term named like one of these is refused by the run
    plugins = {t.type: t.spec for t in others if t.type not in reserved}
    known = (
        METRICS
        + (Z_METRICS if has_z else ())
        + (("slip",) if has_slip else ())
        + (APPLIED_METRICS if has_applied else ())
        + (PUSH_METRICS if has_pushes and has_z else ())
        + tuple(f"{name}.<key>" for name in plugins)
    )
    head = inner[0] if inner else ""
    fix = (
        f"name a summary key ({', '.join(SUMMARY_PATHS[None][-3:])}, ...) or a metric ({', '.join(known)}); "
        "windows and breakpoints through 'window:' or 'breakpoint:'."
    )
    if head in plugins:
        have = {"z": has_z, "pushes": has_pushes, "applied": has_applied, "slip": has_slip}
        return _term_problem(e.metric, inner, plugins[head], have, fix)
    if head in Z_METRICS and not has_z:
        return "metric", f"'{e.metric}' needs an error z, and this controller has none.", fix
    if head in APPLIED_METRICS and not has_applied:
        return "metric", f"'{e.metric}' needs a perturbations block that acts on the commands.", fix
    if head in PUSH_METRICS and not (has_pushes and has_z):
        return "metric", f"'{e.metric}' needs perturbations.pushes and a controller with an error z.", fix
    if head == "slip" and not has_slip:
        return "metric", f"'{e.metric}' needs a slip log, and this plant keeps none.", fix
    if head not in known:
        return "metric", f"'{e.metric}' is not in the summary of a run of this scenario.", fix
    if head == "slip" and (len(inner) < 2 or inner[1] not in SLIP_KEYS):
        return (
            "metric",
            f"'{e.metric}' is not in metrics.slip.",
            f"use slip.<key> with a key of {', '.join(SLIP_KEYS)}.",
        )
    if head != "slip" and len(inner) > 1:
        return "metric", f"'{e.metric}': {head} is a number, it has no sub-keys.", fix
    return None


def _term_problem(metric: str, inner: list[str], spec, have: dict, fix: str) -> tuple[str, str, str] | None:
    """Why a bound cannot name this key of a plugin's metric term (its block ``metrics.<term>``)."""
    head = inner[0]
    missing = [NEEDS[n] for n in sorted(getattr(spec, "needs", ())) if n in NEEDS and not have[n]]
    if missing:
        return "metric", f"'{metric}' needs {' and '.join(missing)}, which runs of this scenario lack.", fix
    keys = getattr(spec, "keys", ())
    listed = f" with a key of {', '.join(keys)}" if keys else ""
    if len(inner) < 2:
        return (
            "metric",
            f"'{metric}' is the block of the metric term {head}, not a number.",
            f"use {head}.<key>{listed}.",
        )
    if keys and inner[1] not in keys:
        return "metric", f"'{metric}' is not a key of the metric term {head}.", f"use {head}.<key>{listed}."
    return None


#: The statistics a bound may take over a scenario's replicates (``ExpectSpec.stat``).
STATS = ("each", "median", "mean", "min", "max", "fraction")
#: The metrics whose value is true or false: a ``fraction`` bound counts the replicates where it is
#: true; they take ``equals`` and no numeric statistic.
BOOLEAN_METRICS = ("completed", "slip.non_slip.holds", "metrics.slip.non_slip.holds")
#: The summary keys that hold text: only ``equals`` (with ``stat: each``) can bound them.
_NUMERIC_TOP = ("seed", "duration_s", "duration_requested_s", "time_scale", "control_rate_hz", "completed")
TEXT_METRICS = (
    *(k for k in SUMMARY_PATHS[None] if k not in _NUMERIC_TOP),
    "timing.controller_timing",
    "timing.machine",
    "reference_conditioning.blend_order",
)


def _stat_problem(e) -> tuple[str, str, str] | None:
    stat = getattr(e, "stat", "each")
    if e.metric in TEXT_METRICS and (e.min is not None or e.max is not None or stat != "each"):
        return (
            "stat" if stat != "each" else ("min" if e.min is not None else "max"),
            f"'{e.metric}' is text: it has no {stat if stat != 'each' else 'order'} to bound.",
            "bound it with equals (and stat: each), or name a number.",
        )
    if stat == "fraction":
        if e.window is not None or e.breakpoint is not None:
            return (
                "stat",
                "a fraction counts the replicates whose metric is true, and a window's or a breakpoint's "
                "metrics are numbers.",
                "bound the window's metric with median, mean, min, max or each.",
            )
        if e.metric not in BOOLEAN_METRICS:
            return (
                "stat",
                f"a fraction counts the replicates whose metric is true, and '{e.metric}' is not one of "
                f"{', '.join(BOOLEAN_METRICS[:2])}.",
                "bound the fraction of completed, or use median, mean, min, max or each.",
            )
        if e.equals is not None:
            return (
                "equals",
                "a fraction is bounded by min and max, not equals.",
                "give min and/or max in [0, 1].",
            )
        for k in ("min", "max"):
            v = getattr(e, k)
            if v is not None and not 0.0 <= v <= 1.0:
                return k, f"a fraction lies in [0, 1], and {k} = {v}.", "give a share between 0 and 1."
    elif stat != "each":
        if e.equals is not None:
            return (
                "equals",
                f"the {stat} of the replicates is bounded by min and max, not equals.",
                "give min and/or max, or use stat: each to hold every replicate to the value.",
            )
        if e.metric in BOOLEAN_METRICS:
            return "stat", f"'{e.metric}' is true or false: it has no {stat}.", "use stat: fraction."
    return None


def _lookup(summary: dict, path: str):
    node = summary if path.split(".")[0] in summary else summary.get("metrics", {})
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(path)
        node = node[part]
    return node


def where_of(e) -> str:
    """How a report names a bound's metric: ``z_norm_max``, ``jump at breakpoint 5``, ..."""
    if e.window is not None:
        return f"{e.metric} in window {e.window}"
    if e.breakpoint is not None:
        return f"{e.metric} at breakpoint {e.breakpoint}"
    return e.metric


def metric_value(summary: dict, e):
    """The value a bound names in a run's summary.

    Raises
    ------
    KeyError
        The summary does not hold it (the run may have stopped early).
    """
    try:
        if e.window is not None:
            node = summary["metrics"]["windows"][e.window]
            for part in e.metric.split("."):
                node = node[part]
            return node
        if e.breakpoint is not None:
            return summary["metrics"]["breakpoints"][e.breakpoint][e.metric]
        return _lookup(summary, e.metric)
    except (KeyError, IndexError, TypeError):  # TypeError: a window without slip samples (None)
        raise KeyError(where_of(e)) from None


def _against(where: str, value, e, what: str = "is") -> list[Violation]:
    out = []
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if (e.min is not None or e.max is not None) and value is not None and not number:
        return [Violation(where, f"{what} {value!r}, not a number: min and max cannot bound it.")]
    if e.equals is not None and value != e.equals:
        out.append(Violation(where, f"{what} {value!r}, expected {e.equals!r}."))
    if e.min is not None and (value is None or not value >= e.min):
        out.append(Violation(where, f"{what} {value!r}, below the bound min = {e.min}."))
    if e.max is not None and (value is None or not value <= e.max):
        out.append(Violation(where, f"{what} {value!r}, above the bound max = {e.max}."))
    return out


def check_expectations(summary: dict, expect) -> list[Violation]:
    """Evaluate every bound on one run; return the violations (empty when the run meets them all).

    A bound's ``stat`` is read as over one replicate: the run's own value.

    Parameters
    ----------
    summary : dict
        A run's summary.
    expect : sequence of ExpectSpec
        The scenario's bounds.
    """
    out = []
    for e in expect:
        where = where_of(e)
        try:
            value = metric_value(summary, e)
        except KeyError:
            out.append(
                Violation(where, "this metric is not in the summary (the run may have stopped early).")
            )
            continue
        out += _against(where, value, e)
    return out


@dataclass(frozen=True)
class Statistic:
    """A bound's metric over a scenario's replicates.

    Attributes
    ----------
    where : str
        The metric (with its window or breakpoint).
    stat : str
        The statistic the bound takes (:data:`STATS`).
    value : float or bool or None
        The statistic (``each``: whether every replicate met the bound; None when no replicate
        gives the metric).
    values : tuple
        The metric per replicate, in the order of the seeds (None where a replicate lacks it).
    seeds : tuple of int
    holds : bool
        Whether the bound held.
    """

    where: str
    stat: str
    value: object
    values: tuple
    seeds: tuple
    holds: bool = True

    @property
    def given(self) -> list[float]:
        """The replicates' values that are numbers (finite or not)."""
        return [float(v) for v in self.values if isinstance(v, int | float) and not isinstance(v, bool)]

    def spread(self) -> str:
        """``min 0.87, median 1.21, max 1.55 over 6 of 8`` (the numbers given), or ``''``."""
        g = sorted(self.given)
        if not g:
            return ""
        return f"min {g[0]:.4g}, median {_median(g):.4g}, max {g[-1]:.4g} over {len(g)} of {len(self.values)}"


def _median(values: list[float]) -> float:
    g = sorted(values)
    n = len(g)
    return g[n // 2] if n % 2 else 0.5 * (g[n // 2 - 1] + g[n // 2])


def check_replicates(summaries, seeds, expect, reasons=None) -> tuple[list[Violation], list[Statistic]]:
    """Evaluate every bound over a scenario's replicates.

    Parameters
    ----------
    summaries : sequence of dict or None
        Each replicate's summary (None: it wrote none, e.g. its plant could not start).
    seeds : sequence of int
        The replicates' seeds, in the same order.
    expect : sequence of ExpectSpec
        The scenario's bounds, each with its ``stat``.
    reasons : sequence of str or None, optional
        Why each replicate without a summary has none (``bad_input``: its draw was refused), for
        the violations' messages.

    Returns
    -------
    violations : list of Violation
    statistics : list of Statistic
        One per bound, in the order of ``expect``.
    """
    out: list[Violation] = []
    stats: list[Statistic] = []
    n = len(summaries)
    for e in expect:
        where = where_of(e)
        values, missing = [], []
        for s in summaries:
            try:
                values.append(metric_value(s, e) if s is not None else None)
                missing.append(s is None)
            except KeyError:
                values.append(None)
                missing.append(True)
        stat = getattr(e, "stat", "each")
        if stat == "each":
            bad = []
            for k, (seed, s, v, gone) in enumerate(zip(seeds, summaries, values, missing, strict=True)):
                if gone:
                    why = "has no such metric (it may have stopped early)"
                    if s is None:
                        reason = reasons[k] if reasons is not None else None
                        why = "wrote no summary" + (f" ({reason})" if reason else "")
                    bad.append(Violation(f"{where} (seed {seed})", f"the replicate {why}."))
                else:
                    bad += _against(f"{where} (seed {seed})", v, e)
            out += bad
            stats.append(Statistic(where, stat, not bad, tuple(values), tuple(seeds), not bad))
            continue
        if stat == "fraction":
            value = sum(1 for v in values if v is True) / n if n else None
        else:
            numbers = Statistic(where, stat, None, tuple(values), tuple(seeds)).given
            value = None
            if numbers:
                value = {
                    "median": _median,
                    "mean": lambda g: sum(g) / len(g),
                    "min": min,
                    "max": max,
                }[stat](numbers)
        label = f"{where} ({stat} over {n} replicates)"
        bad = (
            [Violation(label, "no replicate gives this metric.")]
            if value is None
            else _against(label, value, e)
        )
        out += bad
        stats.append(Statistic(where, stat, value, tuple(values), tuple(seeds), not bad))
    return out, stats


__all__ = [
    "APPLIED_METRICS",
    "BOOLEAN_METRICS",
    "BREAKPOINT_METRICS",
    "METRICS",
    "NEEDS",
    "OPEN_BLOCKS",
    "PUSH_METRICS",
    "SLIP_KEYS",
    "STATS",
    "SUMMARY_PATHS",
    "WINDOW_METRICS",
    "WINDOW_SLIP_METRICS",
    "Z_METRICS",
    "Z_WINDOW_METRICS",
    "Statistic",
    "Violation",
    "check_expectations",
    "check_replicates",
    "expect_problem",
    "metric_value",
    "where_of",
]
