"""The spread of every bounded figure of the shipped scenarios over seeds, and over builds.

A regression bound must hold on every machine, so its figure's spread is measured first: over
seeds (the draws of a scenario's perturbations) and over builds (MuJoCo releases, the code numba,
numpy and libm generate for another CPU). Each run prints one JSON line: the scenario, the seed,
how it ended, and the value of every metric its ``expect:`` bounds name; ``--summary FILES``
compares such files (one per build) metric by metric.

Usage::

    python scripts/measure_spread.py --seeds 0-7 > A.jsonl                 # this machine's builds
    python scripts/measure_spread.py --seeds 0-7 --scenarios robust_terrain > A_terrain.jsonl
    # another CPU's code (numba, numpy and glibc's libm without FMA and AVX2), its own kernel cache:
    NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=/tmp/generic-cache NPY_DISABLE_CPU_FEATURES="FMA3 AVX2" \\
        GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA python scripts/measure_spread.py --seeds 0 > C.jsonl
    # another MuJoCo: the same command with an environment that has it (pip install mujoco==4.1.0)
    python scripts/measure_spread.py --summary A.jsonl C.jsonl

A seed whose draw the scenario refuses (a terrain on which the snake does not come to rest) is a
line with ``refused``; a scenario that draws nothing from its seed gives the same numbers at
every seed, which the summary shows as a spread of zero.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def measure(names: list[str], seeds: list[int]) -> None:
    from snakectl.analysis.checks import metric_value, where_of
    from snakectl.io.errors import ScenarioError
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import run_scenario

    for name in names:
        for seed in seeds:
            line = {"scenario": name, "seed": seed}
            try:
                scen = load_scenario(name, {"outputs.figures": False, "seed": seed, "replicates": 1})
            except ScenarioError as exc:
                print(json.dumps({**line, "refused": exc.message}), flush=True)
                continue
            t0 = time.perf_counter()
            with tempfile.TemporaryDirectory() as tmp:
                s = run_scenario(scen, Path(tmp) / "run", artifacts="none").summary
            values = {}
            for e in scen.spec.expect:
                try:
                    values[where_of(e)] = metric_value(s, e)
                except KeyError:
                    values[where_of(e)] = None
            line.update(
                completed=s["completed"],
                stop_reason=s["stop_reason"],
                duration_s=s["duration_s"],
                wall_s=round(time.perf_counter() - t0, 1),
                values=values,
            )
            print(json.dumps(line), flush=True)


def summary(files: list[str]) -> None:
    """Per scenario and metric: min and max over the seeds of each file, and the largest relative
    difference between the files at a seed they share."""
    runs: dict[str, dict[tuple[str, int], dict]] = {}
    for f in files:
        runs[f] = {}
        for text in Path(f).read_text().splitlines():
            d = json.loads(text)
            runs[f][(d["scenario"], d["seed"])] = d
    names = sorted({k[0] for r in runs.values() for k in r})
    for name in names:
        print(f"== {name}")
        for f, r in runs.items():
            mine = {seed: d for (n, seed), d in r.items() if n == name}
            refused = sorted(seed for seed, d in mine.items() if "refused" in d)
            ran = {seed: d for seed, d in mine.items() if "values" in d}
            if not mine:
                continue
            print(f"  {f}: seeds {min(mine)}-{max(mine)}, {len(ran)} ran, refused {refused or 'none'}")
            metrics = next(iter(ran.values()))["values"] if ran else {}
            for m in metrics:
                vals = [d["values"][m] for d in ran.values()]
                nums = [v for v in vals if isinstance(v, int | float) and not isinstance(v, bool)]
                if nums:
                    print(f"    {m:55s} {min(nums):.6g} to {max(nums):.6g}")
                else:
                    print(f"    {m:55s} {sorted(set(map(str, vals)))}")
        first = files[0]
        for f in files[1:]:
            worst = 0.0
            for (n, seed), d in runs[first].items():
                other = runs[f].get((n, seed))
                if n != name or "values" not in d or other is None or "values" not in other:
                    continue
                for m, v in d["values"].items():
                    w = other["values"].get(m)
                    if isinstance(v, float) and isinstance(w, float) and v != w:
                        worst = max(worst, abs(v - w) / max(abs(v), 1e-300))
            print(f"  {f} against {first}, same seeds: largest relative difference {worst:.2e}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0-7", help="seeds, e.g. 0-7 or 0,3,5 (default 0-7)")
    p.add_argument("--scenarios", help="comma-separated shipped scenarios (default: every one)")
    p.add_argument("--summary", nargs="+", metavar="FILE", help="compare JSON-line files instead of running")
    args = p.parse_args(argv)
    if args.summary:
        summary(args.summary)
        return 0
    from snakectl.io import shipped

    names = args.scenarios.split(",") if args.scenarios else shipped.names()
    measure(names, _seeds(args.seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
