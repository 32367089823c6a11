"""An online reference governor: the reference's own clock slows down when the wheels' friction
use approaches a budget, and speeds up to a minimum slow-down when it stays below.

The run is cut into governor periods of ``period_s`` run seconds. At the start of each, the
governor reads the largest friction use |F_t| / (mu F_n) over all wheels measured during the
period before (a wheel without contact counts as over the budget: it has lifted off) and sets the
slow-down s at the end of the period:

- over ``friction_budget``: s x 2^(period / double_s), at most ``s_max``;
- under ``relax_below`` x the budget: s x 2^(-period / halve_s), at least ``s_min``;
- between: s kept.

Over the period the clock's rate 1/s passes linearly from its value at the start to that at the
end (:class:`~snakectl.reference.clock.PiecewiseClock`), so the joint-rate command never steps;
the controller's gains follow s(t) at every control instant, as on any varying clock, and the law
is unchanged in form. The governor reacts to what it measured, one period late: the friction use
of a period it is in goes over the budget before it can slow down.

A governed run is simulated twice: :func:`govern` runs the loop with the governor in it and
returns the clock it built; the run that is recorded runs on that clock (its metrics, windows and
recording need the rows' run times up front) and gives the same numbers instant by instant,
because the loop is deterministic and the clock is the same
(``tests/test_governor.py`` checks it).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from snakectl.core import signals
from snakectl.core.spec import Spec, bounded
from snakectl.reference.clock import ClockedReference, ClockedStream, PiecewiseClock
from snakectl.sim.zoh import CompiledLoop, initial_observation, run_chunk


class GovernorSpec(Spec):
    """The online reference governor (``governor:``)."""

    enabled: bool = False
    """Run the reference on the governor's clock (a MuJoCo plant, ``control_mode: zoh``, one number for
    ``time_scale``: the slow-down the run starts at)."""
    friction_budget: bounded(0.0, 1.0) = 0.9
    """Friction use (1 = on the friction cone) over which the governor slows the clock, in (0, 1]."""
    slip_budget_m_s: bounded(0.0, 100.0, lo_open=False) = 0.0
    """Largest lateral slip speed of any wheel's contact point, m/s, over which it slows the clock too
    (the quantity the non-slip assumption bounds; 0: off)."""
    min_load: bounded(0.0, 1.0, lo_open=False) = 0.0
    """A wheel whose normal force falls under this fraction of its static load (the weight / 6) counts
    as over the budget: unloading comes before lift-off, which friction use does not see coming
    (0: off), in [0, 1]."""
    relax_below: bounded(0.0, 1.0) = 0.7
    """Fraction of the budget under which it speeds the clock up again, in (0, 1]."""
    s_min: Annotated[float, Field(ge=1.0, le=1000.0)] = 4.0
    """The fastest slow-down it runs at, 1 <= s_min <= s_max."""
    s_max: Annotated[float, Field(ge=1.0, le=1000.0)] = 32.0
    """The slowest, s_max <= 1000."""
    period_s: bounded(0.0, 100.0) = 0.1
    """Governor period, run s (rounded to a whole number of control periods, at least one; the plant's
    ``slip_rate_hz`` must sample every period)."""
    double_s: bounded(0.0, 1e4) = 0.5
    """Run seconds over which s doubles while the friction use stays over the budget."""
    halve_s: bounded(0.0, 1e4) = 8.0
    """Run seconds over which s halves while it stays under ``relax_below`` x the budget."""


class Governor:
    """The decision rule of :class:`GovernorSpec`.

    Parameters
    ----------
    spec : GovernorSpec
    s0 : float
        The slow-down at the start.
    period : float, optional
        The period as run, s (``period_s`` rounded to the control grid).
    """

    def __init__(self, spec: GovernorSpec, s0: float, period: float | None = None):
        self.spec = spec
        self.s = float(s0)
        period = spec.period_s if period is None else float(period)
        self._up = 2.0 ** (period / spec.double_s)
        self._down = 2.0 ** (-period / spec.halve_s)

    def over(self, use: float, slip: float) -> bool:
        """Whether a period's largest friction use (inf: a wheel unloaded or without contact) and
        lateral slip speed (m/s) are over the budgets."""
        sp = self.spec
        return use > sp.friction_budget or (sp.slip_budget_m_s > 0.0 and slip > sp.slip_budget_m_s)

    def next_scale(self, use: float | None, slip: float = 0.0) -> float:
        """The slow-down at the end of the coming period, from the last period's measurements
        (:meth:`over`); under ``relax_below`` x both budgets it relaxes towards s_min; None (no
        measurement in the period): kept."""
        sp = self.spec
        if use is None:
            return self.s
        if self.over(use, slip):
            self.s = min(sp.s_max, self.s * self._up)
        elif use < sp.relax_below * sp.friction_budget and (
            sp.slip_budget_m_s == 0.0 or slip < sp.relax_below * sp.slip_budget_m_s
        ):
            self.s = max(sp.s_min, self.s * self._down)
        return self.s


def govern(
    plant,
    controller,
    paper,
    rows,
    spec: GovernorSpec,
    s0: float,
    dt: float,
    end_tau: float,
    measure,
    margin: float,
    on_period=None,
    channel=None,
):
    """Run the closed loop with the governor in it, period by period, and return its clock.

    Parameters
    ----------
    plant : MujocoPlant
        Reset, settled (a plant with a compiled loop).
    controller : Controller
        Not yet reset; with a compiled form and ``rescale_time``.
    paper : Reference
        The unscaled reference (paper time).
    rows : sequence of (t0, t1)
        Its rows, paper s.
    spec : GovernorSpec
    s0 : float
        The slow-down at t = 0 (the controller's spec is time-scaled by it).
    dt : float
        Control period, s.
    end_tau : float
        Paper time at which the run ends, s.
    measure : callable
        ``measure()``: (the largest friction use over all wheels in the samples since the last
        call, inf for a wheel unloaded or without contact; the largest lateral slip speed of a
        wheel, m/s), or (None, None) when no sample came.
    margin : float
        ``stop.singular_margin``, rad.
    on_period : callable, optional
        ``on_period(k0, state, ctrl)`` after each period with its first instant and its
        measurements and controller outputs (the rows it ran).
    channel : Channel, optional
        The perturbation channel (started here); the recorded run restarts it from the same seed,
        and its draws are those of the same instants, so both runs see the same perturbations.

    Returns
    -------
    clock : PiecewiseClock
        Covering ``end_tau`` (held at its last rate after a stop).
    facts : dict
        ``periods``, ``period_instants``, ``s_max_reached`` and ``s_min_reached`` (over the run,
        to ``end_tau``), ``periods_over_budget``, and ``stopped`` (the loop's stop message, if it
        stopped before ``end_tau``, or None).
    """
    m = max(1, round(spec.period_s / dt))
    clock = PiecewiseClock(rows, s0)
    ref = ClockedReference(paper, clock, s0)
    gov = Governor(spec, s0, m * dt)
    clock.append(m * dt, s0)  # the first period, before anything was measured, at s0
    obs, _ = initial_observation(plant, ref, channel)
    controller.reset(obs)
    loop = CompiledLoop(controller.compiled(), channel, controller.signals, dt, margin)
    stream = ClockedStream(ref)
    tns = np.zeros(m, dtype=np.int64)
    j, over, stopped, t_stop = 0, 0, None, np.inf
    heard = len(signals.received())
    while True:
        signals.raise_if_received(heard)  # a stop signal ends the governing too
        samples = stream.sample(np.arange(j * m, (j + 1) * m) * dt)
        record, state, ctrl, _ = loop.chunk(samples, j * m, final=False)
        k, why = run_chunk(plant, record, tns)
        if why is not None:
            stopped = why.message
            t_stop = (j * m + k) * dt
        if on_period is not None:
            on_period(j * m, state[:k], ctrl[:k])
        j += 1
        if stopped is not None or clock.tau_knots[-1] >= end_tau:
            break
        use, slip = measure()
        over += use is not None and gov.over(use, slip)
        clock.append((j + 1) * m * dt, gov.next_scale(use, slip))
    if clock.tau_knots[-1] < end_tau:  # after a stop: the rest at the last rate
        t_last, r_last = clock.t_knots[-1], 1.0 / clock.scales[-1]
        clock.append(t_last + (end_tau - clock.tau_knots[-1]) / r_last + m * dt, clock.scales[-1])
    t_end = float(clock.run_time(end_tau))
    if stopped is not None and t_stop > t_end:  # in the tail of the last period, past the run
        stopped = None
    inside = clock.t_knots <= t_end
    s_run = np.append(clock.scales[inside], clock.scale(t_end))
    facts = {
        "periods": j,
        "period_instants": m,
        "s_max_reached": float(s_run.max()),
        "s_min_reached": float(s_run.min()),
        "periods_over_budget": int(over),
        "stopped": stopped,
    }
    return clock, facts


__all__ = ["Governor", "GovernorSpec", "govern"]
