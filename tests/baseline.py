"""The metrics baseline of the shipped scenarios (``tests/data/scenario_metrics.json``): what it
records, on which CPU model and builds, and how it is recorded again.

``python tests/baseline.py`` runs every shipped scenario (at its own seed; figures off) and writes
the record with this machine's CPU model and builds. Record again only for a deliberate change of
behaviour, or for new pinned builds (``constraints.txt``), and say why in the commit;
``tests/test_regression.py`` compares every later run with it, bit for bit, where the CPU model and
the builds are the record's.
"""

from __future__ import annotations

import json
import platform
import sys
import tempfile
from importlib import metadata
from pathlib import Path

#: The distributions whose builds decide the last bits of the numbers.
BUILDS = ("mujoco", "numba", "llvmlite", "numpy", "scipy")
#: The summary keys the record keeps per scenario.
KEYS = ("completed", "stop_reason", "duration_s", "initial", "metrics", "transversality_along_run")
RECORD = Path(__file__).with_name("data") / "scenario_metrics.json"


def builds() -> dict[str, str]:
    """The installed version of each of :data:`BUILDS`, and Python's (major.minor)."""
    out = {name: metadata.version(name) for name in BUILDS}
    out["python"] = ".".join(platform.python_version_tuple()[:2])
    return out


def record() -> dict:
    """Run every shipped scenario and return the record (not written)."""
    import llvmlite.binding as llvm

    from snakectl.io import shipped
    from snakectl.io.loading import load_scenario
    from snakectl.io.run import run_scenario

    scenarios = {}
    for name in shipped.names():
        scen = load_scenario(name, {"outputs.figures": False})
        with tempfile.TemporaryDirectory() as tmp:
            summary = run_scenario(scen, Path(tmp) / "run", artifacts="none").summary
        scenarios[name] = json.loads(json.dumps({k: summary[k] for k in KEYS}))
        print(f"{name}: completed {summary['completed']}", file=sys.stderr, flush=True)
    host = {"machine": platform.machine(), "cpu": llvm.get_host_cpu_name(), "builds": builds()}
    return {"recorded_on": host, "scenarios": scenarios}


if __name__ == "__main__":
    RECORD.write_text(json.dumps(record(), indent=1) + "\n")
    print(f"wrote {RECORD}")
