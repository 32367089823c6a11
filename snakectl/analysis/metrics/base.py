"""What every metric term shares: the term's interface, the facts of the run its factory receives,
the settings base with what a term declares of its keys, and the error series most terms read.

Errors are measured in the world frame: the position error is the distance from P_c to the
reference origin, m; the heading error is ``theta - theta_r`` folded into (-pi, pi], rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from snakectl.core.spec import Spec

if TYPE_CHECKING:
    from snakectl.sim.result import RunResult

#: ||z|| below this is treated as the numerical floor when fitting decay rates.
Z_FLOOR = 1e-12


def position_error(run: RunResult) -> np.ndarray:
    """|P_c - origin of g_r| per sample, m.

    Parameters
    ----------
    run : RunResult
        A run or a chunk of one.

    Returns
    -------
    ndarray, shape (n,)
    """
    return np.linalg.norm(run.g[:, :2] - run.ref.g_r[:, :2], axis=1)


def heading_error(run: RunResult) -> np.ndarray:
    """theta - theta_r folded into (-pi, pi] per sample, rad.

    Parameters
    ----------
    run : RunResult
        A run or a chunk of one.

    Returns
    -------
    ndarray, shape (n,)
    """
    d = run.g[:, 2] - run.ref.g_r[:, 2]
    return (d + np.pi) % (2 * np.pi) - np.pi


def z_norm_or_nan(run: RunResult) -> np.ndarray:
    """||z|| per sample, or NaN throughout for a controller without an error z (an open-loop gait).

    Parameters
    ----------
    run : RunResult
        A run or a chunk of one.

    Returns
    -------
    ndarray, shape (n,)
    """
    zn = run.z_norm
    return np.full(run.t.size, np.nan) if zn is None else zn


@dataclass(frozen=True)
class MetricContext:
    """What a metric term's factory knows of the run before its first sample.

    Attributes
    ----------
    rows : tuple of (float, float)
        The rows of the reference table the run reaches, ``[t0, t1)``, s (the last one ends at
        most one control period after the run's duration).
    dt : float or None
        The control period, s (None: a run summarised without it; its samples' time differences
        stand in).
    pushes : tuple of (float, float)
        The control instants ``[t0, t1)`` each push of ``perturbations.pushes`` acts on, s, in the
        scenario's order.
    ctrl_limit : float or None
        The joint-rate command limit of a physical plant, rad/s (None: the plant has none).
    """

    rows: tuple = ()
    dt: float | None = None
    pushes: tuple = ()
    ctrl_limit: float | None = None

    @classmethod
    def of(cls, rows, ctrl_limit=None, pushes=(), dt=None) -> MetricContext:
        """A context from the arguments of :class:`~snakectl.analysis.metrics.OnlineMetrics`.

        Parameters
        ----------
        rows : sequence of (t0, t1)
            Rows of the reference table, s.
        ctrl_limit : float, optional
            Joint-rate command limit, rad/s.
        pushes : sequence of (t0, t1), optional
            The control instants each push acts on, s.
        dt : float, optional
            Control period, s.

        Returns
        -------
        MetricContext
        """
        return cls(
            rows=tuple((float(a), float(b)) for a, b in rows),
            dt=dt,
            pushes=tuple((float(a), float(b)) for a, b in pushes),
            ctrl_limit=ctrl_limit,
        )


class MetricTerm:
    """One metric of a run's summary, folded in chunk by chunk: an online reducer.

    The loop hands every control sample to :meth:`add` once, in order, in chunks (each a
    :class:`~snakectl.sim.result.RunResult` of one sample or more, at the control rate); the term
    keeps what its metric needs (running extrema, sums, the last few samples), never the run, so
    that a run of any length is summarised in constant memory. :meth:`result` gives its keys.
    A term is registered with ``snakectl.register("metric", NAME, Spec, factory)``:
    ``factory(spec, context)`` (a :class:`MetricContext`) returns the term, or None where it
    does not apply to the run.
    """

    def __call__(self, k0: int, chunk: RunResult) -> None:
        """The loops' sink interface (``on_chunk(k0, chunk)``, :mod:`snakectl.sim.record`)."""
        self.add(chunk)

    def add(self, chunk: RunResult) -> None:
        """Fold in the next samples of the run.

        Parameters
        ----------
        chunk : RunResult
            The next control samples, one or more.
        """
        raise NotImplementedError

    def result(self) -> dict:
        """The term's keys over the samples folded in so far (plain numbers, lists, mappings).

        Returns
        -------
        dict
        """
        raise NotImplementedError


class MetricSpec(Spec):
    """The settings of a metric term, with what it declares of its keys (class attributes).

    Scenarios do not configure metric terms: the spec is built from its defaults, so every
    field needs one. Subclassing this is optional (any :class:`snakectl.Spec` with a
    ``type: Literal[NAME]`` field registers); its class attributes tell ``snakectl validate``
    which ``expect:`` bounds can name the term's keys.
    """

    #: The keys of the term's result that hold a number, which an ``expect:`` bound may name
    #: (empty, in a term that is not built in: any key of its block).
    keys: ClassVar[tuple[str, ...]] = ()
    #: The keys of its result that hold lists (windows, breakpoints, pushes): named through
    #: ``window:`` or ``breakpoint:`` bounds, or not at all.
    lists: ClassVar[tuple[str, ...]] = ()
    #: What a run must have for the keys to hold numbers: ``"z"`` (a controller with an error z),
    #: ``"pushes"`` (perturbations.pushes), ``"applied"`` (a perturbation channel on the
    #: commands), ``"slip"`` (a plant that keeps a slip log).
    needs: ClassVar[frozenset[str]] = frozenset()


class LineFit:
    """Least-squares line y = a t + b, folded in batch by batch (Chan's pairwise update of the
    centred sums), so that a fit over a whole run needs no sample kept."""

    def __init__(self):
        self.n = 0
        self.t_mean = 0.0
        self.y_mean = 0.0
        self.stt = 0.0
        self.sty = 0.0

    def add(self, t: np.ndarray, y: np.ndarray) -> None:
        """Fold in the points (t, y) (any units; the slope is in units of y per unit of t)."""
        nb = t.size
        if nb == 0:
            return
        tb, yb = float(t.mean()), float(y.mean())
        dt_, dy_ = t - tb, y - yb
        stt_b, sty_b = float(dt_ @ dt_), float(dt_ @ dy_)
        na = self.n
        n = na + nb
        d_t, d_y = tb - self.t_mean, yb - self.y_mean
        self.stt += stt_b + d_t * d_t * na * nb / n
        self.sty += sty_b + d_t * d_y * na * nb / n
        self.t_mean += d_t * nb / n
        self.y_mean += d_y * nb / n
        self.n = n

    def slope(self) -> float | None:
        """The fitted slope a (None with fewer than 3 points or all at one t)."""
        return self.sty / self.stt if self.n >= 3 and self.stt > 0.0 else None


__all__ = [
    "Z_FLOOR",
    "LineFit",
    "MetricContext",
    "MetricSpec",
    "MetricTerm",
    "heading_error",
    "position_error",
    "z_norm_or_nan",
]
