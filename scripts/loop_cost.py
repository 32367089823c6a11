"""The cost of a closed loop per control instant, and what a scenario's perturbations add to it.

Shared by ``bench_kinematic.py`` and ``bench_mujoco.py``. A scenario is timed with its
``perturbations:`` block and without it (``perturbations: {}``), the two runs back to back and
repeated, so that the ratio of each pair survives this machine's slow spells; the figure is the
median of the pairs' ratios. The time is the loop's own (``RunResult.wall_s``: building the plant,
settling and choosing alpha(0) are set-up), divided by the run's control instants.
"""

from __future__ import annotations

import numpy as np

from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario


def loop_us(scenario, overrides: dict) -> float:
    """The loop's wall time per control instant of one run, us."""
    run, _, _, _ = simulate_scenario(load_scenario(scenario, overrides))
    assert run.completed, run.stop_message
    return 1e6 * run.wall_s / run.t.size


def perturbation_cost(scenario, overrides: dict, repeats: int) -> dict:
    """The scenario's cost per control instant with and without its perturbations.

    Parameters
    ----------
    scenario : str or Path
        A scenario file or a shipped scenario's name.
    overrides : dict
        Dotted keys applied to both runs (a shorter ``duration``, the perturbations of a scenario
        that has none).
    repeats : int
        Pairs timed.

    Returns
    -------
    dict
        ``perturbed_us`` and ``plain_us`` (medians, us per instant), ``ratio`` (median of the
        pairs' ratios), ``lo`` and ``hi`` (the pairs' extreme ratios).
    """
    overrides = {**overrides, "expect": []}  # bounds on the perturbations name what the plain run lacks
    plain = {**overrides, "perturbations": {}}
    loop_us(scenario, {**overrides, "duration": min(1.0, overrides.get("duration", 1.0))})  # compile
    pairs = []
    for _ in range(repeats):
        pairs.append((loop_us(scenario, overrides), loop_us(scenario, plain)))
    a = np.array(pairs)
    r = a[:, 0] / a[:, 1]
    return {
        "perturbed_us": float(np.median(a[:, 0])),
        "plain_us": float(np.median(a[:, 1])),
        "ratio": float(np.median(r)),
        "lo": float(r.min()),
        "hi": float(r.max()),
    }


def report(label: str, cost: dict, target: float) -> bool:
    """Print one line of :func:`perturbation_cost`; whether the ratio meets ``target``."""
    ok = cost["ratio"] <= target
    print(
        f"  {label:42s} {cost['perturbed_us']:7.2f} us vs {cost['plain_us']:7.2f} us without: "
        f"x{cost['ratio']:.2f} ({cost['lo']:.2f} to {cost['hi']:.2f})   target <= {target:g}: "
        f"{'ok' if ok else 'MISSED'}"
    )
    return ok
