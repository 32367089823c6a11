"""Benchmark of a study's execution: the local pool with 1 and 2 workers and a Dask local cluster.

A 16-point kinematic study (the paper's scenario, 4 x 4 over eps and k_g, the full 60 s with the
controller at 2 kHz: about 3 s of work per point on the machine of docs/performance.md; no figures or
recordings) is swept, alternately, with

* the local pool, 1 worker (the baseline);
* the local pool, 2 workers: points per hour >= 1.7x the baseline's on a 2-core machine;
* a Dask ``LocalCluster`` of 2 single-threaded worker processes on 127.0.0.1 (dashboard off),
  started before the timing: its wall time within 15 % of the 2-worker pool's;

each ``--repeats`` times, medians reported. Each sweep's wall time includes starting its worker
processes, building (loading) the kernels in the first, every point and the tables. The overhead
per point is the study's own cost: wall / points minus the mean wall of a point's run in its
worker (loading its scenario and ``run_scenario``: the row's ``wall_s``), measured with 1 worker:
target <= 0.3 s. The cost of ``run_scenario`` around its loop (the compile-phase dry run, the
metrics, the files) is reported beside it, against the loop's own ``timing.wall_s``.

Usage: ``python scripts/bench_sweep.py [--repeats N] [--check]`` (``--check``: exit 1 if a target
is missed).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = f"""
name: bench
base: {ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"}
set: {{outputs.figures: false, control_rate_hz: 2000.0}}
grid:
  controller.tf.eps: [0.5, 0.75, 1.0, 1.25]
  controller.k_g: [0.5, 1.0, 2.0, 3.0]
"""
TARGET_SPEEDUP = 1.7
TARGET_OVERHEAD_S = 0.3
TARGET_DASK = 1.15


def one(study, out: Path, executor) -> tuple[float, list[dict]]:
    from snakectl.study.sweep import sweep

    t0 = time.perf_counter()
    outcome = sweep(study, out, executor)
    wall = time.perf_counter() - t0
    assert outcome.status == "completed" and len(outcome.rows) == len(study.points), outcome.status
    return wall, outcome.rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()

    from distributed import LocalCluster

    from snakectl.study.cluster import DaskExecutor
    from snakectl.study.points import load_study
    from snakectl.study.pool import LocalPool

    tmp = Path(tempfile.mkdtemp(prefix="snakectl-bench-sweep-"))
    (tmp / "bench.yaml").write_text(STUDY)
    study = load_study(tmp / "bench.yaml")
    n = len(study.points)
    walls = {"pool1": [], "pool2": [], "dask2": []}
    overheads = []
    around_loop = []
    try:
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster:
            # a first sweep outside the timing: the numba cache filled, the files in the page cache
            one(study, tmp / "warm", LocalPool(2, tmp / "warm" / "workers"))
            for r in range(args.repeats):
                for name in ("pool1", "pool2", "dask2"):
                    out = tmp / f"{name}-{r}"
                    if name == "dask2":
                        ex = DaskExecutor(cluster.scheduler_address, None)
                    else:
                        ex = LocalPool(int(name[-1]), out / "workers")
                    wall, rows = one(study, out, ex)
                    walls[name].append(wall)
                    if name == "pool1":
                        runs = [r_["wall_s"] for r_ in rows]
                        overheads.append(wall / n - statistics.fmean(runs))
                        around_loop.append(
                            statistics.fmean(r_["wall_s"] - r_["timing.wall_s"] for r_ in rows)
                        )
                    shutil.rmtree(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in walls.items()}
    speedup = med["pool1"] / med["pool2"]
    dask_ratio = med["dask2"] / med["pool2"]
    overhead = statistics.median(overheads)
    report = {
        "points": n,
        "wall_s_median": med,
        "points_per_hour": {k: 3600 * n / v for k, v in med.items()},
        "speedup_2_workers": speedup,
        "overhead_per_point_s": overhead,
        "run_scenario_around_its_loop_s": statistics.median(around_loop),
        "dask_over_pool": dask_ratio,
        "walls_s": walls,
    }
    print(json.dumps(report, indent=1))
    ok = speedup >= TARGET_SPEEDUP and overhead <= TARGET_OVERHEAD_S and dask_ratio <= TARGET_DASK
    print(
        f"2 workers: {speedup:.2f}x the points per hour of 1 (target >= {TARGET_SPEEDUP}); overhead "
        f"{overhead:.3f} s per point (target <= {TARGET_OVERHEAD_S}); Dask local cluster "
        f"{dask_ratio:.3f}x the pool's wall (target <= {TARGET_DASK}): {'all met' if ok else 'MISSED'}"
    )
    return 1 if args.check and not ok else 0


if __name__ == "__main__":
    raise SystemExit(main())
