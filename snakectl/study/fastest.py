"""The fastest per-row schedule that keeps a scenario physically real.

A uniform slow-down makes every row of the reference pay for the worst one. This search gives
each row its own slow-down s (a ``time_scale`` list, :mod:`snakectl.reference.clock`), the smallest of
a ladder of candidates at which the run up to the end of that row still meets the criteria: it
completes, no wheel lifts off at any physics step, the worst wheel's lateral slip RMS stays under
a bound (in % of the speed RMS, as ``metrics.slip`` reports it), and, if given, the friction use
stays under a budget. Rows are decided in order, because a row inherits the state the rows
before it leave (the transient after a step of v_r is paid in the row that follows it; with
``reference.blend_s``, a row's trial runs on through the blend into the next row); within
a row the ladder is bisected, which assumes that a slower row is not worse than a faster one
(true of the rows measured; a row where it fails is found too slow, never too fast, since every
accepted prefix was run).

With ``head`` > 0, each row after the first is split into its first ``head`` seconds (paper time)
and the rest, each searched on its own: the steps of v_r sit at the row starts, and a slow head
lets the body of the row run faster.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from snakectl.analysis.slip import NON_SLIP_LATERAL_RMS_PCT
from snakectl.reference.clock import RunClock

#: The slow-downs tried, fastest first.
DEFAULT_LADDER = (1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0)


@dataclass(frozen=True)
class Criteria:
    """What a physically real run must meet.

    Attributes
    ----------
    slip_pct : float
        Bound on ``metrics.slip.worst_wheel_lateral_rms_pct``, % of the speed RMS.
    friction_budget : float or None
        Bound on ``metrics.slip.friction_use_max`` (1 = on the friction cone); None: no bound.
    """

    slip_pct: float = NON_SLIP_LATERAL_RMS_PCT
    friction_budget: float | None = None

    def verdict(self, summary: dict) -> str | None:
        """None if the run meets the criteria, else why not (one phrase)."""
        if not summary.get("completed"):
            return f"did not complete ({summary.get('stop_reason')})"
        slip = (summary.get("metrics") or {}).get("slip") or {}
        if not slip:
            return "no slip metrics (the plant keeps no slip log)"
        lat = slip.get("worst_wheel_lateral_rms_pct")
        if lat is None or not lat < self.slip_pct:
            return f"lateral slip {lat:.3g} % >= {self.slip_pct:g} %"
        lift = slip.get("liftoff_fraction_max") or 0.0
        if lift > 0.0:
            return f"a wheel lifted off ({lift:.2g} of the steps)"
        use = slip.get("friction_use_max")
        if self.friction_budget is not None and use is not None and use > self.friction_budget:
            return f"friction use {use:.3g} > {self.friction_budget:g}"
        return None


@dataclass
class Trial:
    """One run of the search: the rows up to ``row`` under ``factors``."""

    row: int
    factors: list[float]
    verdict: str | None
    summary: dict

    @property
    def ok(self) -> bool:
        """Whether the run met the criteria."""
        return self.verdict is None


@dataclass
class Schedule:
    """The outcome of :func:`search_fastest`.

    Attributes
    ----------
    table : list of dict
        The reference rows (split into heads and bodies with ``head`` > 0), paper time.
    factors : list of float
        One slow-down per row.
    feasible : bool
        Whether every row met the criteria at some rung of the ladder.
    stuck_row : int or None
        The first row that met them at no rung (then later rows keep the last rung).
    trials : list of Trial
    final : dict or None
        The summary of the whole run under ``factors`` (the last trial when it covers the run).
    ramp_s, blend_s : float
        The scenario's ``time_scale_ramp_s`` and ``reference.blend_s`` (the ramps of the clock
        change the rows' run times).
    duration : float or None
        The scenario's ``duration``, paper s (the last row counts up to it); None: the table's end.
    """

    table: list[dict]
    factors: list[float]
    feasible: bool
    stuck_row: int | None
    trials: list[Trial] = field(default_factory=list)
    final: dict | None = None
    ramp_s: float = 0.0
    blend_s: float = 0.0
    duration: float | None = None

    def _row_run_times(self) -> np.ndarray:
        """Each row's simulated time up to the scenario's ``duration``, s, on the schedule's clock."""
        rows = [(r["t0"], r["t1"]) for r in self.table]
        clock = RunClock(rows, self.factors, self.ramp_s, self.blend_s)
        if self.duration is None or self.duration >= rows[-1][1]:
            return np.diff(clock.row_times)
        bounds = np.minimum([rows[0][0]] + [r[1] for r in rows], self.duration)
        return np.diff(clock.run_time(bounds))

    @property
    def run_time_s(self) -> float:
        """Simulated time of the whole schedule, s."""
        return float(self._row_run_times().sum())

    def rows_report(self) -> list[dict]:
        """Per row: paper span, s, run time and its share, and the final run's slip in the row."""
        total = self.run_time_s
        windows = ((self.final or {}).get("metrics") or {}).get("windows") or []
        out = []
        times = self._row_run_times()
        for i, (r, s) in enumerate(zip(self.table, self.factors, strict=True)):
            w = windows[i] if i < len(windows) and windows[i] else {}
            slip = w.get("slip") or {}
            run = float(times[i])
            out.append(
                {
                    "row": i,
                    "paper_t0_s": r["t0"],
                    "paper_t1_s": r["t1"],
                    "time_scale": s,
                    "run_time_s": run,
                    "share_pct": 100.0 * run / total if total else math.nan,
                    "lateral_slip_pct": slip.get("worst_wheel_lateral_rms_pct"),
                    "friction_use_max": slip.get("friction_use_max"),
                    "position_error_max_m": w.get("position_error_max_m"),
                }
            )
        return out

    def table_lines(self) -> list[str]:
        """Where the time goes, row by row, as text: a header, a line per row, the footnote."""
        lines = [
            f"{'row':>3}  {'paper time, s':>15}  {'s':>5}  {'run time, s':>11}  {'share':>6}  "
            f"{'slip %*':>7}  {'friction':>8}"
        ]
        for r in self.rows_report():
            slip = "-" if r["lateral_slip_pct"] is None else f"{r['lateral_slip_pct']:.3f}"
            use = "-" if r["friction_use_max"] is None else f"{r['friction_use_max']:.2f}"
            lines.append(
                f"{r['row']:>3}  {r['paper_t0_s']:>6g} - {r['paper_t1_s']:<6g}  {r['time_scale']:>5g}  "
                f"{r['run_time_s']:>11.1f}  {r['share_pct']:>5.1f}%  {slip:>7}  {use:>8}"
            )
        lines.append(
            "* the worst wheel's lateral slip RMS in the row, in % of the whole run's speed RMS "
            "(metrics.windows[i].slip)."
        )
        return lines


def split_heads(table: list[dict], head: float) -> list[dict]:
    """Each row after the first, longer than ``head`` s, cut into [t0, t0 + head) and the rest
    (the same v_r(t): the second part starts at v + dv_dt head)."""
    out = []
    for i, r in enumerate(table):
        dv = list(r.get("dv_dt", [0.0, 0.0, 0.0]))
        if i == 0 or head <= 0 or r["t1"] - r["t0"] <= head:
            out.append({"t0": r["t0"], "t1": r["t1"], "v": list(r["v"]), "dv_dt": dv})
            continue
        mid = r["t0"] + head
        out.append({"t0": r["t0"], "t1": mid, "v": list(r["v"]), "dv_dt": dv})
        v_mid = [v + a * head for v, a in zip(r["v"], dv, strict=True)]
        out.append({"t0": mid, "t1": r["t1"], "v": v_mid, "dv_dt": dv})
    return out


def search_fastest(
    path,
    overrides: dict | None = None,
    criteria: Criteria | None = None,
    ladder=DEFAULT_LADDER,
    head: float = 0.0,
    progress=None,
) -> Schedule:
    """Search the per-row slow-downs of a scenario (see the module's description).

    Parameters
    ----------
    path : str or Path
        The scenario file (a MuJoCo plant, or any plant that reports ``metrics.slip``).
    overrides : dict, optional
        Dotted-key overrides, as ``--set``.
    criteria : Criteria, optional
    ladder : sequence of float
        Candidate slow-downs (each >= 1), tried from the fastest.
    head : float
        Paper seconds split off the start of each row and searched on their own (0: no split).
    progress : callable, optional
        ``progress(trial)`` after each run.

    Returns
    -------
    Schedule
    """
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import run_scenario

    criteria = Criteria() if criteria is None else criteria
    ladder = sorted(float(s) for s in ladder)
    overrides = dict(overrides or {})
    base = load_scenario(path, overrides)
    duration = base.spec.duration
    blend = base.spec.reference.blend_s
    table = [
        {"t0": r.t0, "t1": r.t1, "v": list(r.v), "dv_dt": list(r.dv_dt)}
        for r in base.spec.reference.rows
        if r.t0 < duration
    ]
    table = split_heads(table, head)
    n = len(table)
    chosen: list[float] = []
    trials: list[Trial] = []
    stuck = None
    with tempfile.TemporaryDirectory(prefix="snakectl-fastest-") as tmp:

        def attempt(i: int, s: float) -> Trial:
            factors = [*chosen, s] + [s] * (n - i - 1)
            # a blended boundary's window belongs to both rows: the row's trial runs through the
            # whole window into the next row (at the row's own s), so its exit is paid for here
            end = min(duration, table[i]["t1"] + 0.5 * blend)
            scen = load_scenario(
                path,
                {
                    **overrides,
                    "reference.table": table,
                    "time_scale": factors,
                    "duration": end,
                    "expect": [],
                    "outputs.figures": False,
                },
            )
            summary = run_scenario(scen, Path(tmp) / f"row{i}_s{s:g}", artifacts="none").summary
            if summary.get("stop_reason") in ("interrupted", "terminated"):
                raise KeyboardInterrupt
            trial = Trial(i, factors, criteria.verdict(summary), summary)
            trials.append(trial)
            if progress is not None:
                progress(trial)
            return trial

        for i in range(n):
            lo, hi = 0, len(ladder) - 1  # the answer is the first feasible rung in [lo, hi]
            best = None
            while lo <= hi:
                mid = (lo + hi) // 2
                t = attempt(i, ladder[mid])
                if t.ok:
                    best, hi = (mid, t), mid - 1
                else:
                    lo = mid + 1
            if best is None:
                stuck = i
                chosen += [ladder[-1]] * (n - i)
                break
            chosen.append(ladder[best[0]])
            last = best[1]
    final = None
    if stuck is None:
        final = last.summary
    return Schedule(
        table, chosen, stuck is None, stuck, trials, final, base.spec.time_scale_ramp_s, blend, duration
    )


class _NoAliases(yaml.SafeDumper):
    """A YAML dumper that writes repeated values out (no ``&id001`` anchors)."""

    def ignore_aliases(self, data) -> bool:
        return True


def scenario_text(
    source_text: str,
    schedule: Schedule,
    name: str,
    criteria: Criteria,
    source: str | None = None,
    command: str | None = None,
    settings: dict | None = None,
) -> str:
    """The scenario file of a schedule: the source scenario with its table and ``time_scale``
    replaced and an ``expect:`` block holding the criteria and the simulated time, headed by a
    comment with the command and the table of where the time goes (YAML text). ``settings``:
    dotted keys to validated values (the search's ``--set``), written into the file."""
    data = yaml.safe_load(source_text)
    for key, value in (settings or {}).items():
        *parents, leaf = key.split(".")
        node = data
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    src = data.get("name", "the scenario")
    data["name"] = name
    budget = "" if criteria.friction_budget is None else f", friction use <= {criteria.friction_budget:g}"
    data["description"] = (
        f"The reference of {src} with one slow-down per row, found by snakectl fastest (worst wheel's "
        f"lateral slip RMS < {criteria.slip_pct:g} %, no lift-off{budget}): "
        f"{schedule.run_time_s:.0f} s simulated."
    )
    data.setdefault("reference", {})["table"] = schedule.table
    data["reference"].pop("generator", None)
    data["time_scale"] = schedule.factors
    expect = [
        {"metric": "completed", "equals": True},
        {
            "metric": "duration_s",
            "max": round(schedule.run_time_s + 1e-6, 6),
            "note": "the schedule's simulated time (+ 1 us for the rounding of the control grid)",
        },
        {"metric": "slip.worst_wheel_lateral_rms_pct", "max": criteria.slip_pct},
        {"metric": "slip.liftoff_fraction_max", "max": 0.0},
    ]
    if criteria.friction_budget is not None:
        expect.append({"metric": "slip.friction_use_max", "max": criteria.friction_budget})
    data["expect"] = expect
    lines = [f"# Written by snakectl fastest from {source or src}: one slow-down per row of its reference,"]
    lines.append(f"# {schedule.run_time_s:.0f} s of simulated time.")
    if command:
        lines.append(f"#   {command}")
    lines += [f"# {line}" for line in schedule.table_lines()]
    body = yaml.dump(data, Dumper=_NoAliases, sort_keys=False, default_flow_style=None, width=100)
    return "\n".join(lines) + "\n" + body


__all__ = [
    "DEFAULT_LADDER",
    "Criteria",
    "Schedule",
    "Trial",
    "scenario_text",
    "search_fastest",
    "split_heads",
]
