"""Benchmark: what writing the Rerun recording costs against the run it records.

Runs the kinematic paper scenario (as shipped: continuous mode, 2 kHz, default recording rate)
and prints the wall time of the simulation loop and of ``write_recording`` for the same run,
measured in the same process, and their ratio (target <= 20 %).

Usage: ``python scripts/bench_recording.py [--check] [--repeats N]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from snakectl.io.loading import load_scenario
from snakectl.io.recording import write_recording
from snakectl.io.run import run_scenario, simulate_scenario
from snakectl.plants.base import Geometry

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_section5.yaml"
TARGET = 0.20


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the target is missed")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    scen = load_scenario(PAPER, {"outputs.figures": False})
    with tempfile.TemporaryDirectory() as tmp:
        outcome = run_scenario(scen, Path(tmp) / "warm")  # compile, and get the time series
        ts = dict(np.load(Path(tmp) / "warm" / "timeseries.npz"))
        loops, recs = [], []
        for i in range(args.repeats):
            run, _, _, _ = simulate_scenario(scen)
            loops.append(run.wall_s)
            t0 = time.perf_counter()
            write_recording(
                Path(tmp) / f"r{i}.rrd",
                outcome.summary,
                scen.text,
                ts,
                scen.gamma,
                Geometry(),
            )
            recs.append(time.perf_counter() - t0)
    loop, rec = float(np.median(loops)), float(np.median(recs))
    ratio = rec / loop
    print(
        f"kinematic paper run ({scen.spec.control_mode}, {scen.spec.control_rate_hz:g} Hz, recording at "
        f"{scen.spec.outputs.record_rate_hz:g} Hz, {ts['t'].size} samples), median of {args.repeats}:"
    )
    print(
        f"  simulation loop {loop:6.3f} s   recording {rec:6.3f} s   ratio {100 * ratio:5.1f} %   "
        f"target <= {100 * TARGET:g} %: {'ok' if ratio <= TARGET else 'MISSED'}"
    )
    return 0 if (ratio <= TARGET or not args.check) else 1


if __name__ == "__main__":
    sys.exit(main())
