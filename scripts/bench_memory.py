"""Benchmark of a run's memory against its length: peak RSS of ``snakectl run`` for kinematic
runs of 5e5, 5e6 and 5e7 control steps.

Each run is the paper's scenario on the kinematic plant at 1 kHz (zero-order hold), its table
followed by a straight line at 0.3 m/s up to the duration that gives the step count, figures on
and the record rate of the file (100 Hz), run by the CLI in a child process whose peak resident
set is read from ``wait4``. A 2 s run of the same scenario, in the same session and after a
first one that fills the kernel cache, is the baseline (interpreter, numba, Rerun and matplotlib
loaded, kernels loaded from the cache): the figure that matters is what a run adds to it.
Targets: the 5e6-step run <= 600 MB, and the 5e7-step run completes.

Usage: ``python scripts/bench_memory.py [--steps 5e5,5e6,5e7] [--check]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
TARGET_MB = {5_000_000: 600.0}


def scenario(steps: int, folder: Path) -> Path:
    """The paper's scenario at 1 kHz, zero-order hold, lengthened to ``steps`` control steps."""
    data = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    duration = (steps - 1) / 1000.0
    data.update(name=f"bench_memory_{steps}", duration=duration, control_rate_hz=1000.0, control_mode="zoh")
    data["expect"] = []
    end = data["reference"]["table"][-1]["t1"]
    if duration > end:
        data["reference"]["table"].append({"t0": end, "t1": duration, "v": [0.3, 0.0, 0.0]})
    path = folder / f"bench_memory_{steps}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def run(steps: int, out: Path) -> tuple[float, float, dict]:
    """(peak RSS MB, wall s, summary) of one CLI run of ``steps`` control steps at 1 kHz."""
    path = scenario(steps, out.parent)
    cmd = [sys.executable, "-m", "snakectl.cli", "run", str(path), "--out", str(out), "--progress", "none"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read()
    proc.returncode = os.waitstatus_to_exitcode(status)
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    if proc.returncode not in (0, 1):
        raise SystemExit(f"the {steps}-step run failed (exit {proc.returncode}): {err.strip()}")
    return usage.ru_maxrss / 1024.0, wall, summary  # ru_maxrss is in kB on Linux


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", default="5e5,5e6,5e7", help="comma-separated step counts")
    ap.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    args = ap.parse_args()
    counts = [int(float(x)) for x in args.steps.split(",")]
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        run(2001, Path(tmp) / "warm-up")  # compiles the kernels if the cache lacks them (LLVM's memory)
        base_mb, base_wall, _ = run(2001, Path(tmp) / "baseline")
        print(f"baseline (2e3 steps): peak RSS {base_mb:7.1f} MB, {base_wall:6.1f} s wall")
        for n in counts:
            mb, wall, s = run(n, Path(tmp) / f"run{n}")
            target = TARGET_MB.get(n)
            verdict = ""
            if target is not None:
                verdict = f"   target <= {target:g} MB: {'ok' if mb <= target else 'MISSED'}"
            ok &= target is None or mb <= target
            done = s.get("completed")
            ok &= bool(done)
            npz = (Path(tmp) / f"run{n}" / "timeseries.npz").stat().st_size / 2**20
            rrd = (Path(tmp) / f"run{n}" / "recording.rrd").stat().st_size / 2**20
            print(
                f"{n:9.1e} steps: peak RSS {mb:7.1f} MB (+{mb - base_mb:6.1f} over the baseline), "
                f"{wall:6.1f} s wall, completed: {done}; timeseries.npz {npz:.0f} MB, "
                f"recording.rrd {rrd:.0f} MB{verdict}"
            )
    return 0 if (ok or not args.check) else 1


if __name__ == "__main__":
    sys.exit(main())
