"""Shared fixtures and markers.

* ``rng``: a numpy generator seeded from the test's own id, so that every test draws the same
  numbers on every run, whatever else runs before it.
* ``ROOT``, ``SCENARIOS``: the repository root and its shipped scenarios.
* tiers: ``pytest`` runs the fast tier (every unit, mathematics, bad-input and short closed-loop
  test, on both plants: minutes); ``pytest --tier full`` the tests marked ``full`` (every shipped
  scenario in full, over its replicates, the notebook, the site, the viewer, signals, studies on a
  pool and on Dask); ``--tier all`` both. A test named on the command line (``FILE::TEST``) runs
  whatever its tier. CI runs the fast tier, then the full one.
"""

from __future__ import annotations

import os
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "snakectl" / "scenarios").glob("*.yaml"))
#: The rerun command-line tool of this environment.
RERUN = str(Path(sys.executable).with_name("rerun"))
#: The environment for the rerun binary: its analytics off (the binary reads CI, not
#: RERUN_ANALYTICS), so that a test run contacts no address.
RERUN_ENV = dict(os.environ, CI="1", RERUN_ANALYTICS="0")


TIERS = ("fast", "full", "all")


def _test_id(path: str, name: str) -> str:
    """A test's id with its file's absolute path: the same test however the command line names it."""
    return f"{Path(path).resolve().as_posix()}::{name}"


def pytest_addoption(parser):
    parser.addoption(
        "--tier",
        choices=TIERS,
        default="fast",
        help="fast (the default: unit, mathematics, bad-input, short closed loops), full (the tests "
        "marked full: whole scenarios, replicates, notebook, site, viewer, studies), or all",
    )


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "full: the full tier (whole scenarios, replicates, notebook, site, viewer, studies)"
    )
    workers = getattr(config.option, "numprocesses", None)
    if workers and not hasattr(config, "workerinput") and not config.option.collectonly:
        _warm_kernels()


#: Builds (or loads) the kernels of every kind of run the shipped scenarios make, in one process.
_WARM = """
from snakectl.io import shipped
from snakectl.study.worker import warm
for name in shipped.names():
    warm({"base": str(shipped.folder("scenario") / f"{name}.yaml"), "overrides": {}})
"""


def _warm_kernels() -> None:
    """Compile the kernels once before pytest-xdist starts its workers: numba's on-disk cache is
    not safe for two processes compiling into it at once (the study pool does the same)."""
    import subprocess
    import time

    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _WARM], capture_output=True, text=True, env=RERUN_ENV)
    if proc.returncode != 0:
        raise RuntimeError(f"building the kernels before the workers start failed:\n{proc.stderr[-3000:]}")
    print(f"kernels built or loaded in {time.perf_counter() - t0:.1f} s before the workers started")


def pytest_collection_modifyitems(config, items):
    tier = config.getoption("--tier")
    if tier == "all":
        return
    # a test named by its id (FILE::TEST) runs whatever its tier; the others of the run keep theirs
    named = [_test_id(*a.split("::", 1)) for a in map(str, config.args) if "::" in a]
    keep, drop = [], []
    for item in items:
        full = item.get_closest_marker("full") is not None
        ident = _test_id(str(item.path), item.nodeid.split("::", 1)[1])
        chosen = any(ident == n or ident.startswith((n + "[", n + "::")) for n in named)
        (keep if chosen or full == (tier == "full") else drop).append(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


@pytest.fixture
def rng(request) -> np.random.Generator:
    """A generator seeded from the test's node id (deterministic, independent of test order)."""
    return np.random.default_rng(zlib.crc32(request.node.nodeid.encode()))


@pytest.fixture(scope="session")
def root() -> Path:
    """The repository root."""
    return ROOT


def random_shapes(rng, n: int, margin: float) -> np.ndarray:
    """n random non-singular shapes (rad): |phi_i| < pi - margin and |phi1 - phi2| > margin."""
    out = []
    while len(out) < n:
        p = rng.uniform(-np.pi + margin, np.pi - margin, size=2)
        if abs(p[0] - p[1]) > margin:
            out.append(p)
    return np.array(out)
