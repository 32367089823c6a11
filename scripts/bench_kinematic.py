"""Benchmark of the controller and of the kinematic paper run.

Prints, on this machine:

* the median time of one controller evaluation (transverse function, its derivatives and the
  law (24)-(25)) inside a compiled loop, as the MuJoCo and continuous loops run it: target
  <= 5 us; the same evaluation called once from Python (the kernel plus numba's dispatch),
  against the same code run as plain Python/numpy (numba disabled, in a subprocess of this
  run); and through the Python Controller protocol (``TFController.command`` with an
  ``Observation``), as the zero-order-hold loop on the kinematic plant calls it;
* the wall time of the 60 s paper scenario at a 1 kHz control rate on the kinematic plant, in
  both control modes (zero-order hold and continuous-time RK4), against the simulated time:
  target <= 2 s;
* the zero-order-hold loop's cost per control instant on that run (law, channel, RK4 hold: one
  compiled kernel) against one compiled evaluation of the law: target <= 3x;
* what the perturbations of ``robust_noise`` and ``robust_delay`` add per control instant against
  the same scenarios without them, timed in pairs (``loop_cost.py``): target <= 1.3x.

Usage: ``python scripts/bench_kinematic.py [--check]`` (``--check``: exit 1 if a target is missed).
Compilation is excluded: every measurement is preceded by a warm-up call.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from loop_cost import loop_us, perturbation_cost, report

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
TARGET_CONTROLLER_US = 5.0
TARGET_RUN_S = 2.0
TARGET_LOOP_OVER_LAW = 3.0
TARGET_PERTURBED = 1.3


def machine() -> str:
    model = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{model} ({os.cpu_count()} logical CPUs), {platform.system()} {platform.machine()}, "
        f"Python {platform.python_version()}"
    )


def time_law_in_kernel(states_file: str, reps: int) -> float:
    """Median over the stored states of one control_law evaluation inside a compiled loop, us:
    what the compiled loops (MuJoCo, continuous RK4) pay per evaluation, without the cost of a
    call from Python."""
    import numba

    from snakectl.control.tf.law import OUT_SIZE, control_law

    @numba.njit
    def repeat(g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q, cp, out, n):
        for _ in range(n):
            control_law(g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q, cp, out)

    d = np.load(states_file)
    cp = d["cp"]
    out = np.zeros(OUT_SIZE)
    per = []
    for k in range(d["g"].shape[0]):
        a = (d["g"][k], d["phi"][k], d["g_r"][k], d["v_r"][k], d["eta_r"][k], d["eta_r_dot"][k])
        Q = np.ascontiguousarray(d["alpha"][k, 1:].reshape(3, 3))
        repeat(*a, float(d["alpha"][k, 0]), Q, cp, out, 1)  # compile (first state only)
        t0 = time.perf_counter_ns()
        repeat(*a, float(d["alpha"][k, 0]), Q, cp, out, reps)
        per.append((time.perf_counter_ns() - t0) / reps / 1e3)
    return float(np.median(per))


def time_law(states_file: str, reps: int) -> float:
    """Median wall time of one control_law call over the stored states, us."""
    from snakectl.control.tf.law import OUT_SIZE, control_law

    d = np.load(states_file)
    cp = d["cp"]
    out = np.zeros(OUT_SIZE)
    args = [
        (
            d["g"][k],
            d["phi"][k],
            d["g_r"][k],
            d["v_r"][k],
            d["eta_r"][k],
            d["eta_r_dot"][k],
            float(d["alpha"][k, 0]),
            np.ascontiguousarray(d["alpha"][k, 1:].reshape(3, 3)),
        )
        for k in range(d["g"].shape[0])
    ]
    for a in args[:3]:  # compile
        control_law(*a, cp, out)
    per = []
    for a in args:
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            control_law(*a, cp, out)
        per.append((time.perf_counter_ns() - t0) / reps / 1e3)
    return float(np.median(per))


def time_protocol(states_file: str, reps: int) -> float:
    """Median wall time of one ``TFController.command`` call (Observation in, output out), us."""
    from snakectl.control.base import Observation
    from snakectl.control.tf import TFController, TFControllerSpec

    d = np.load(states_file)
    ctl = TFController(TFControllerSpec())
    obs = [
        Observation(
            0.0,
            d["g"][k],
            d["phi"][k],
            np.zeros(2),
            d["g_r"][k],
            d["v_r"][k],
            d["eta_r"][k],
            d["eta_r_dot"][k],
        )
        for k in range(d["g"].shape[0])
    ]
    ctl.set_alpha(d["alpha"][0])
    ctl.command(obs[0], 1e-3)  # compile
    per = []
    for k, o in enumerate(obs):
        ctl.set_alpha(d["alpha"][k])
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            ctl.command(o, 0.0)
        per.append((time.perf_counter_ns() - t0) / reps / 1e3)
    return float(np.median(per))


def sample_states(path: str, n: int) -> None:
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import simulate_scenario

    scen = load_scenario(PAPER, {"control_mode": "zoh", "control_rate_hz": 1000.0})
    run, _, _, _ = simulate_scenario(scen)
    idx = np.linspace(0, run.t.size - 1, n).astype(int)
    np.savez(
        path,
        g=run.g[idx],
        phi=run.phi[idx],
        g_r=run.ref.g_r[idx],
        v_r=run.ref.v_r[idx],
        eta_r=run.ref.eta_r[idx],
        eta_r_dot=run.ref.eta_r_dot[idx],
        alpha=run.signal("alpha")[idx],
        cp=scen.controller_spec().packed(),
    )


def time_run(mode: str, repeats: int) -> tuple[float, float]:
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import simulate_scenario

    scen = load_scenario(PAPER, {"control_mode": mode, "control_rate_hz": 1000.0})
    simulate_scenario(
        load_scenario(PAPER, {"control_mode": mode, "control_rate_hz": 1000.0, "duration": 1.0})
    )
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run, _, _, _ = simulate_scenario(scen)
        walls.append(time.perf_counter() - t0)
        assert run.completed, run.stop_message
    return float(np.median(walls)), scen.spec.duration


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    ap.add_argument("--states", type=int, default=400, help="states sampled from the paper run")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per mode (median)")
    ap.add_argument("--pairs", type=int, default=7, help="timed pairs per perturbed scenario (median)")
    ap.add_argument("--_law-only", dest="law_only", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.law_only:
        print(json.dumps({"us": time_law(args.law_only, reps=3)}))
        return 0

    print(f"machine: {machine()}")
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        states = str(Path(tmp) / "states.npz")
        sample_states(states, args.states)
        in_kernel = time_law_in_kernel(states, reps=200)
        compiled = time_law(states, reps=50)
        protocol = time_protocol(states, reps=50)
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        res = subprocess.run(
            [sys.executable, __file__, "--_law-only", states],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        plain = json.loads(res.stdout.strip().splitlines()[-1])["us"]
    verdict = "ok" if in_kernel <= TARGET_CONTROLLER_US else "MISSED"
    ok &= in_kernel <= TARGET_CONTROLLER_US
    print(
        f"controller evaluation (TF + derivatives + law), median over {args.states} states of the paper run:"
    )
    print(
        f"  inside a compiled loop {in_kernel:6.2f} us   target <= {TARGET_CONTROLLER_US:g} us: {verdict}"
        "   (what the MuJoCo and continuous loops pay)"
    )
    print(
        f"  one call from Python   {compiled:6.2f} us   plain Python/numpy {plain:8.1f} us   "
        f"speed-up x{plain / compiled:.1f}"
    )
    print(
        f"  through the Controller protocol (TFController.command, Observation): {protocol:.2f} us "
        f"(x{protocol / compiled:.2f} of the call from Python; what the Python hold loop pays)"
    )
    print(
        "paper scenario, 60 s simulated, 1 kHz control rate, kinematic plant (median of "
        f"{args.repeats} runs, alpha(0) search included):"
    )
    for mode, label in (
        ("zoh", "zero-order hold, 1 law call per step"),
        ("continuous", "continuous-time RK4, 4 law calls per step"),
    ):
        wall, sim = time_run(mode, args.repeats)
        verdict = "ok" if wall <= TARGET_RUN_S else "MISSED"
        ok &= wall <= TARGET_RUN_S
        print(
            f"  {mode:10s} {wall:6.2f} s wall = {sim / wall:5.1f}x real time "
            f"({label})   target <= {TARGET_RUN_S:g} s: {verdict}"
        )
    per_instant = float(
        np.median(
            [loop_us(PAPER, {"control_mode": "zoh", "control_rate_hz": 1000.0}) for _ in range(args.repeats)]
        )
    )
    in_kernel_now = time_law_in_kernel(states_path_again(args.states), reps=200)
    ratio = per_instant / in_kernel_now
    ok &= ratio <= TARGET_LOOP_OVER_LAW
    print(
        f"  zero-order-hold loop per control instant {per_instant:.2f} us = x{ratio:.2f} one compiled law "
        f"evaluation ({in_kernel_now:.2f} us, measured again now)   target <= {TARGET_LOOP_OVER_LAW:g}: "
        f"{'ok' if ratio <= TARGET_LOOP_OVER_LAW else 'MISSED'}"
    )
    print(f"perturbations per control instant, kinematic plant (median of {args.pairs} pairs):")
    for name in ("robust_noise", "robust_delay"):
        ok &= report(name, perturbation_cost(name, {}, args.pairs), TARGET_PERTURBED)
    return 0 if (ok or not args.check) else 1


def states_path_again(n: int) -> str:
    """States of the paper run for a law timing taken right beside the loop's."""
    path = str(Path(tempfile.mkdtemp()) / "states.npz")
    sample_states(path, n)
    return path


if __name__ == "__main__":
    sys.exit(main())
