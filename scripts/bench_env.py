"""Benchmark of the tracking environment's step against snakectl's native MuJoCo loop.

Prints, on this machine, measured in the same process and interleaved (machines here are
noisy), the wall time per control step over the first 10 s of
``snakectl/scenarios/paper_section5_mujoco_fast.yaml`` (250 Hz, four physics steps of 1 ms each) of

* the native closed loop (``snakectl run``'s compiled loop: controller and physics in one kernel),
* ``env.step`` of the dm_control environment with the actions given (the TF law's, replayed),
* ``env.step`` with the TF policy computing each action (``snakectl.envs.tf_policy``), and
* the same through Gymnasium (``gymnasium.make("snakectl/Tracking-v0")``, the TF policy),

the median over the repeats of each and the ratio of the environment's step to the native
loop's (target <= 2).

Usage: ``python scripts/bench_env.py [--repeats N] [--check]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np

import snakectl.envs as envs
from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

ROOT = Path(__file__).resolve().parents[1]
FAST = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_fast.yaml"
OVERRIDES = {"duration": 2.5}  # paper seconds: 10 s at the first rows' s = 4
TARGET_RATIO = 2.0


def native() -> tuple[float, np.ndarray]:
    run, *_ = simulate_scenario(load_scenario(FAST, OVERRIDES))
    return run.wall_s / (run.t.size - 1), run.ctrl[:, :2].copy()


def env_replay(env, actions) -> float:
    ts = env.reset()
    t0 = time.perf_counter()
    for a in actions[:-1]:
        ts = env.step(a)
    assert ts.last()
    return (time.perf_counter() - t0) / (len(actions) - 1)


def env_policy(env) -> float:
    policy = envs.tf_policy(env)
    ts = env.reset()
    n = 0
    t0 = time.perf_counter()
    while not ts.last():
        ts = env.step(policy(ts))
        n += 1
    return (time.perf_counter() - t0) / n


def gym_policy(env) -> float:
    policy = envs.tf_policy(env)
    obs, _ = env.reset(seed=0)
    n, done = 0, False
    t0 = time.perf_counter()
    while not done:
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        done = terminated or truncated
        n += 1
    return (time.perf_counter() - t0) / n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--check", action="store_true", help=f"exit 1 if the ratio exceeds {TARGET_RATIO}")
    args = ap.parse_args()
    env = envs.load(FAST, **OVERRIDES)
    gym_env = gymnasium.make("snakectl/Tracking-v0", scenario=str(FAST), **OVERRIDES)
    _, actions = native()  # compiles the kernels
    env_replay(env, actions)
    env_policy(env)
    times: dict[str, list[float]] = {"native": [], "env.step": [], "env.step + tf": [], "gymnasium + tf": []}
    for _ in range(args.repeats):
        per, actions = native()
        times["native"].append(per)
        times["env.step"].append(env_replay(env, actions))
        times["env.step + tf"].append(env_policy(env))
        times["gymnasium + tf"].append(gym_policy(gym_env))
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"{k:>16}: {1e6 * v:8.1f} us per control step ({v / med['native']:.2f} x native)")
    ratio = med["env.step"] / med["native"]
    print(f"environment step / native loop: {ratio:.2f} (target <= {TARGET_RATIO})")
    return 1 if args.check and ratio > TARGET_RATIO else 0


if __name__ == "__main__":
    sys.exit(main())
