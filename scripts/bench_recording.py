"""Benchmark: what writing the Rerun recording (and a video) costs against the run it records.

Runs the kinematic paper scenario (as shipped: continuous mode, 2 kHz, default recording rate)
and prints the wall time of the simulation loop and of ``write_recording`` for the same run,
measured in the same process, and their ratio (target <= 20 %). Then the MuJoCo paper scenario
over its first MUJOCO_S seconds (before it tips over): the loop, the recording that draws the
simulation's bodies and contacts, and the MP4 (``outputs.video`` defaults: 640x480, 30 fps,
rendered offscreen by EGL in a spawned process), each per simulated second and against the loop.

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
PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
PAPER_MUJOCO = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco.yaml"
TARGET = 0.20
MUJOCO_S = 4.0


def bench_mujoco(repeats: int) -> None:
    """Loop, recording and video of a MuJoCo run, per simulated second, medians of ``repeats``."""
    from snakectl.io.schema import VideoSpec
    from snakectl.io.video import render_video

    scen = load_scenario(PAPER_MUJOCO, {"duration": MUJOCO_S, "outputs.figures": False})
    with tempfile.TemporaryDirectory() as tmp:
        outcome = run_scenario(scen, Path(tmp) / "warm")
        ts = dict(np.load(Path(tmp) / "warm" / "timeseries.npz"))
        loops, recs, vids = [], [], []
        for i in range(repeats):
            run, _, plant, _ = simulate_scenario(scen)
            loops.append(run.wall_s)
            drawing = plant.drawing()
            t0 = time.perf_counter()
            write_recording(
                Path(tmp) / f"m{i}.rrd", outcome.summary, scen.text, ts, scen.gamma, plant.geometry, drawing
            )
            recs.append(time.perf_counter() - t0)
            log, col = plant.slip_log(), plant.layout.columns
            video = render_video(
                drawing, log[:, col["t"]][:, 0], log[:, col["qpos"]], Path(tmp) / f"v{i}.mp4", VideoSpec()
            )
            vids.append(video.wall_s)
    loop, rec, vid = (float(np.median(x)) for x in (loops, recs, vids))
    sim = float(run.t[-1])
    print(
        f"MuJoCo paper run, first {sim:g} s ({ts['slip_t'].size} drawn physics samples), median of {repeats}:"
    )
    print(
        f"  per simulated second: loop {loop / sim:6.3f} s   recording {rec / sim:6.3f} s "
        f"({rec / loop:5.1f} x the loop)   video 640x480 at 30 fps {vid / sim:6.3f} s "
        f"({vid / loop:5.0f} x the loop)"
    )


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
    bench_mujoco(args.repeats)
    return 0 if (ratio <= TARGET or not args.check) else 1


if __name__ == "__main__":
    sys.exit(main())
