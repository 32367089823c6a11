"""Shared fixtures and markers.

* ``rng``: a numpy generator seeded from the test's own id, so that every test draws the same
  numbers on every run, whatever else runs before it.
* ``ROOT``, ``SCENARIOS``: the repository root and its shipped scenarios.
* marker ``slow``: a test that runs whole scenarios or waits for subprocesses (minutes); CI runs
  every test, ``-m "not slow"`` gives a quick pass while working.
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


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: runs whole scenarios or subprocesses (deselect with -m 'not slow')"
    )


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
