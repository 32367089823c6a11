"""Benchmark of the closed loop on the MuJoCo plant against a bare ``mj_step`` loop.

Prints, on this machine, measured in the same process and interleaved (machines here are
noisy): the wall time per physics step of

* a bare Python loop of ``mujoco.mj_step`` on the same model (slip sensors included), and
* the TF closed loop with the controller at every physics step (control rate = 1 / timestep),
  slip log on (one row per physics step), on the time-scaled paper scenario (the loop's own
  wall time: building the model, settling and choosing alpha(0) are set-up, not per step);

their ratio (target <= 1.6), and the real-time factor of the whole time-scaled paper scenario
(``snakectl/scenarios/paper_section5_mujoco_slow.yaml``) as it is shipped; and what sensor noise,
an actuation delay and a rate limit add per control instant to ``straight_line`` on MuJoCo, against
the same run without them, timed in pairs (``loop_cost.py``): target <= 1.1x.

Usage: ``python scripts/bench_mujoco.py [--check] [--skip-full]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from loop_cost import perturbation_cost, report

from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

ROOT = Path(__file__).resolve().parents[1]
SLOW = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_slow.yaml"
TARGET_RATIO = 1.6
TARGET_PERTURBED = 1.1
#: straight_line on MuJoCo with noise on every sensor, a 3-period actuation delay and a rate limit.
PERTURBED_MUJOCO = {
    "plant": {"type": "mujoco"},
    "duration": 20.0,
    "perturbations": {
        "sensor_noise": {"std": {"x": 0.002, "y": 0.002, "theta": 0.002, "phi": 0.002, "phi_dot": 0.01}},
        "delay": {"actuation_s": 0.012},
        "actuator": {"rate_limit_rad_s": 1.0},
    },
}


def bare(plant, n: int) -> float:
    m, d = plant.model, plant.data
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return (time.perf_counter() - t0) / n


def closed_loop(sim_s: float) -> tuple[float, object]:
    scen = load_scenario(
        SLOW,
        {
            "duration": sim_s / load_scenario(SLOW).time_scale,
            "control_rate_hz": 1000.0,
            "plant.slip_rate_hz": None,
            "plant.timestep": 0.001,
        },
    )
    run, _, plant, _ = simulate_scenario(scen)
    wall = run.wall_s  # the loop itself: model building, settling and alpha(0) are set-up
    steps = round(run.t[-1] / plant.timestep)
    assert plant.slip_log().shape[0] >= steps, "slip log is not at every physics step"
    return wall / max(1, steps), plant


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the target is missed")
    ap.add_argument("--skip-full", action="store_true", help="skip the full time-scaled run")
    # many short pairs rather than a few long ones: this machine's slow spells last seconds, and
    # the median of 15 pairs is not moved by the few pairs they fall on
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per closed-loop sample")
    ap.add_argument("--repeats", type=int, default=15, help="pairs (closed loop, bare loop) measured")
    ap.add_argument("--pairs", type=int, default=7, help="pairs (perturbed, plain) of straight_line timed")
    args = ap.parse_args()

    closed_loop(1.0)  # compile the kernels
    loops, bares = [], []
    for _ in range(args.repeats):  # each pair back to back: the ratio survives the machine's drifts
        per_loop, plant = closed_loop(args.seconds)
        loops.append(per_loop)
        bares.append(bare(plant, round(args.seconds / plant.timestep)))
    ratios = np.array(loops) / np.array(bares)
    loop_us, bare_us = 1e6 * float(np.median(loops)), 1e6 * float(np.median(bares))
    ratio = float(np.median(ratios))
    ok = ratio <= TARGET_RATIO
    print(f"per physics step (median of {args.repeats}, {args.seconds:g} s simulated each, timestep 1 ms):")
    print(f"  bare mj_step loop        {bare_us:7.2f} us")
    print(
        f"  TF closed loop + slip log {loop_us:6.2f} us   ratio {ratio:.2f} (median of the pairs; "
        f"{ratios.min():.2f} to {ratios.max():.2f})   target <= {TARGET_RATIO:g}: {'ok' if ok else 'MISSED'}"
    )
    cost = perturbation_cost("straight_line", PERTURBED_MUJOCO, args.pairs)
    print(f"perturbations per control instant, MuJoCo plant (median of {args.pairs} pairs):")
    ok &= report("straight_line + noise, delay, rate limit", cost, TARGET_PERTURBED)
    if not args.skip_full:
        scen = load_scenario(SLOW)
        t0 = time.perf_counter()
        run, _, _, _ = simulate_scenario(scen)
        wall = time.perf_counter() - t0
        print(
            f"time-scaled paper scenario (s = {scen.time_scale:g}, {scen.duration:g} s simulated, "
            f"control {scen.spec.control_rate_hz:g} Hz): {wall:.1f} s wall, "
            f"real-time factor {run.t[-1] / wall:.1f}, completed: {run.completed}"
        )
    return 0 if (ok or not args.check) else 1


if __name__ == "__main__":
    sys.exit(main())
