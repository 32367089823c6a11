"""The ``metrics`` block of ``summary.json``: the registered metric terms that apply to a run,
composed into one sink of the loops.

Where a term's keys go: those of a built-in term (one registered by a module of this package)
are the block's own keys, merged in the order of :data:`BUILTIN` (``metrics.z_norm_max``,
``metrics.windows``, ...); every other term (a plugin's) gets a block of its own under its name,
``metrics.<name>``, after the built-in keys (the run puts them after ``slip`` too), in
registration order. One built-in term,
``command_stats``, feeds ``metrics.slip.actuators`` through the slip validation instead
(:meth:`OnlineMetrics.command_stats`).
"""

from __future__ import annotations

from pydantic import ValidationError

from snakectl.analysis.metrics.base import MetricContext, MetricTerm
from snakectl.core import registry
from snakectl.core.registry import Component

#: The package whose modules register the built-in terms.
_PACKAGE = __name__.rpartition(".")[0]
#: The built-in terms in the order of their keys in the metrics block. The order is part of the
#: summary's format (``tests/data/scenario_metrics.json`` holds it), so it is written here rather
#: than left to the order of imports, which the linter sorts.
BUILTIN = (
    "z_norm",
    "pose_error",
    "joints",
    "windows",
    "breakpoints",
    "pushes",
    "applied_rates",
    "command_stats",
)
#: Built-in terms whose keys are not the metrics block's: the slip validation of a physical plant
#: reads them into ``metrics.slip.actuators``.
ELSEWHERE = ("command_stats",)
#: Keys of the metrics block that no term gives: ``slip`` (the slip validation, added by the run).
RUN_KEYS = ("slip",)


class MetricTermError(ValueError):
    """A registered metric term that cannot be composed into a run's metrics (a name its block
    would share with a key of the metrics block, a spec without defaults, a factory that returns
    no term).

    Parameters
    ----------
    term : str
        The term's registered name.
    problem : str
        What is wrong.
    fix : str
        What to do about it.
    """

    def __init__(self, term: str, problem: str, fix: str):
        self.term, self.problem, self.fix = term, problem, fix
        super().__init__(f"metric term {term!r}: {problem} Fix: {fix}")


def is_builtin(entry: Component) -> bool:
    """Whether a registered metric term is built in (its spec defined in this package)."""
    return entry.spec.__module__.startswith(_PACKAGE + ".")


def registered_terms() -> tuple[tuple[Component, ...], tuple[Component, ...]]:
    """The registered metric terms: the built-in ones in the order of their keys, then the others
    in registration order.

    Returns
    -------
    builtin : tuple of Component
    others : tuple of Component
    """
    entries = registry.components("metric")
    builtin = [e for e in entries if is_builtin(e)]
    unlisted = [e.type for e in builtin if e.type not in BUILTIN]
    if unlisted:  # a new built-in term: its place among the keys is a decision, not an accident
        raise RuntimeError(f"built-in metric terms missing from BUILTIN: {unlisted}")
    builtin.sort(key=lambda e: BUILTIN.index(e.type))
    return tuple(builtin), tuple(e for e in entries if not is_builtin(e))


def reserved_names() -> tuple[str, ...]:
    """The names a term that is not built in may not take: the keys of the metrics block (its block
    would take their place)."""
    builtin, _ = registered_terms()
    keys = [k for e in builtin for k in (*getattr(e.spec, "keys", ()), *getattr(e.spec, "lists", ()))]
    return tuple(dict.fromkeys(keys + list(RUN_KEYS)))


def metric_terms(context: MetricContext) -> dict[str, MetricTerm]:
    """The registered metric terms that apply to a run, by name, in the order of their keys.

    Parameters
    ----------
    context : MetricContext
        The run's facts (rows, control period, pushes, command limit).

    Returns
    -------
    dict of str to MetricTerm
        Each term its factory built from its spec's defaults (a factory returning None: the term
        does not apply to this run).

    Raises
    ------
    MetricTermError
        A term that is not built in is named like a key of the metrics block, its spec cannot be
        built from its defaults, or its factory returned something without ``add`` and
        ``result``.
    """
    builtin, others = registered_terms()
    reserved = reserved_names()
    terms: dict[str, MetricTerm] = {}
    for entry in builtin + others:
        if entry not in builtin and entry.type in reserved:
            raise MetricTermError(
                entry.type,
                f"its block metrics.{entry.type} would take the place of the metrics block's own key "
                f"{entry.type!r}.",
                f"register it under another name (not one of {', '.join(reserved)}).",
            )
        try:
            spec = entry.spec()
        except ValidationError as exc:
            why = exc.errors()[0]["msg"]
            raise MetricTermError(
                entry.type,
                f"its spec {entry.spec.__name__} cannot be built from its defaults ({why}).",
                "give every field of the spec a valid default (no scenario key sets it).",
            ) from None
        term = entry.factory(spec, context)
        if term is None:
            continue
        if not (callable(getattr(term, "add", None)) and callable(getattr(term, "result", None))):
            raise MetricTermError(
                entry.type,
                f"its factory returned {type(term).__name__}, which has no add(chunk) and result().",
                "return a snakectl.MetricTerm (or None where the term does not apply to the run).",
            )
        terms[entry.type] = term
    return terms


class OnlineMetrics:
    """The ``metrics`` block of ``summary.json``, folded in chunk by chunk: the registered metric
    terms that apply to the run (:func:`metric_terms`).

    A sink of the loops (``on_chunk(k0, chunk)``, :mod:`snakectl.sim.record`): it sees every
    control sample once, in order, and hands each chunk to every term, which keeps only running
    extrema, running least-squares sums and the last samples before each row boundary, so a run of
    any length is summarised in constant memory. Maxima, minima and final values are those of the
    whole series exactly; the decay rates equal the least-squares fit over the whole window to
    rounding (about 1e-15 relative, ``tests/test_metrics_online.py``).

    Parameters
    ----------
    rows : sequence of (t0, t1)
        Rows of the reference table, s.
    ctrl_limit : float, optional
        The joint-rate command limit of a physical plant, rad/s: also gather the command
        statistics of its ``metrics.slip.actuators`` block (:meth:`command_stats`).
    pushes : sequence of (t0, t1), optional
        The control instants ``[t0, t1)`` (s) each push acts on: the ``pushes`` block, in the
        scenario's order (per push ``z_before``, ``z_peak``, ``recovery_s``: from t1 until ||z||
        is back at or below ``z_before``, None if it is not before the next later push or the
        run's end, or if the push starts at t = 0), ``push_recovery_s_max`` (None if any did not
        recover) and ``push_z_peak_max`` (None if a push had no sample).
    dt : float, optional
        Control period, s: the applied rates' slew is their change per period divided by it (else by
        the samples' time differences).

    Attributes
    ----------
    context : MetricContext
        What the terms' factories received.
    terms : dict of str to MetricTerm
        The terms, by registered name, in the order of their keys.

    Raises
    ------
    MetricTermError
        A registered term cannot be composed (:func:`metric_terms`).
    """

    def __init__(self, rows, ctrl_limit: float | None = None, pushes=(), dt: float | None = None):
        self.context = MetricContext.of(rows, ctrl_limit=ctrl_limit, pushes=pushes, dt=dt)
        self.terms = metric_terms(self.context)
        builtin, _ = registered_terms()
        self._merged = {e.type for e in builtin} - set(ELSEWHERE)
        self._n = 0

    def __call__(self, k0: int, chunk) -> None:
        self.add(chunk)

    @property
    def samples(self) -> int:
        """Control samples folded in so far."""
        return self._n

    @property
    def blocks(self) -> tuple[str, ...]:
        """The names of the terms whose keys form a block of their own, ``metrics.<name>``."""
        return tuple(n for n in self.terms if n not in self._merged and n not in ELSEWHERE)

    def add(self, run) -> None:
        """Fold in the next samples of the run (a :class:`~snakectl.sim.result.RunResult`).

        Parameters
        ----------
        run : RunResult
            The next control samples; an empty chunk is passed over (no term sees it).
        """
        m = run.t.size
        if m == 0:
            return
        for term in self.terms.values():
            term.add(run)
        self._n += m

    def result(self) -> dict:
        """The metrics of the samples folded in so far (the ``metrics`` block).

        Returns
        -------
        dict
            The built-in terms' keys, then one block per other term (``<name>: {...}``).

        Raises
        ------
        ValueError
            No sample was folded in.
        """
        if self._n == 0:
            raise ValueError("no sample was folded in")
        out: dict = {}
        for name, term in self.terms.items():
            if name in self._merged:
                out.update(term.result())
        for name in self.blocks:
            got = self.terms[name].result()
            if not isinstance(got, dict):  # a block of keys, which expect: bounds name as <name>.<key>
                raise TypeError(f"metric term {name!r}: result() gave {type(got).__name__}, not a dict")
            out[name] = got
        return out

    def command_stats(self) -> dict:
        """The command part of a physical plant's actuator metrics: the share of control instants
        with a joint-rate command at the limit, and the RMS of measured minus commanded joint
        rate, rad/s.

        Returns
        -------
        dict
            ``command_saturated_fraction`` (-), ``rate_tracking_error_rms_rad_s`` (rad/s, None
            if no rate was finite).

        Raises
        ------
        ValueError
            The metrics were made without ``ctrl_limit``.
        """
        term = self.terms.get("command_stats")
        if term is None:
            raise ValueError("OnlineMetrics was made without ctrl_limit")
        return term.result()


def summary_metrics(run, rows) -> dict:
    """The ``metrics`` block of ``summary.json`` for a run held in memory (:class:`OnlineMetrics`
    over its samples).

    Parameters
    ----------
    run : RunResult
    rows : sequence of (t0, t1)
        Rows of the reference table, s.

    Returns
    -------
    dict
    """
    om = OnlineMetrics(rows)
    om.add(run)
    return om.result()


__all__ = [
    "BUILTIN",
    "ELSEWHERE",
    "RUN_KEYS",
    "MetricTermError",
    "OnlineMetrics",
    "is_builtin",
    "metric_terms",
    "registered_terms",
    "reserved_names",
    "summary_metrics",
]
