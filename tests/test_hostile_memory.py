"""Memory and disk: a run holds what it records, not its duration, and a run whose record would
not fit is refused (exit 2) before anything runs."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest
from hostile_cli import PAPER, assert_bad_input, assert_consistent, assert_exit, cli, listing, scenario

from snakectl.io.budget import estimate, record_stride
from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario
from snakectl.sim.record import CHUNK


def _cli_env(tmp, env, *args):
    """The CLI in this process, with the variables ``env`` set for the call."""
    return cli(tmp, *args, env=env)


@pytest.mark.full  # 200 s of simulated time: about 2 s
def test_a_long_run_keeps_only_its_recorded_samples():
    """200 s at 1 kHz recorded at 10 Hz: the loop hands out chunks of at most CHUNK instants and
    keeps 1 in 100 samples (and the last); the metrics still see every instant."""
    scen = load_scenario(
        PAPER, {"control_mode": "zoh", "control_rate_hz": 1000.0, "outputs.record_rate_hz": 10.0}
    )
    stride = record_stride(scen.dt, 10.0)
    sizes = []
    kept, _, _, _ = simulate_scenario(
        scen, record_stride=stride, on_chunk=lambda k0, c: sizes.append(c.t.size)
    )
    assert stride == 100
    assert max(sizes) <= CHUNK and sum(sizes) == scen.n_steps
    assert kept.t.size == np.unique(np.append(np.arange(0, scen.n_steps, stride), scen.n_steps - 1)).size
    np.testing.assert_allclose(np.diff(kept.t[:-1]), 0.1, atol=1e-9)
    assert kept.t[-1] == (scen.n_steps - 1) * scen.dt


@pytest.mark.parametrize("factor", [10, 100])
def test_the_estimate_follows_the_record_not_the_duration(tmp_path, factor):
    """Ten (a hundred) times longer at a tenth (a hundredth) of the record rate: the same estimate
    to a sample; ten times longer at the same rate: ten times the estimate."""
    base = load_scenario(
        scenario(tmp_path, duration=100.0, outputs={"record_rate_hz": 100.0, "figures": False})
    )
    longer = load_scenario(
        scenario(
            tmp_path,
            name="longer",
            duration=100.0 * factor,
            outputs={"record_rate_hz": 100.0 / factor, "figures": False},
        )
    )
    same_rate = load_scenario(
        scenario(
            tmp_path,
            name="same",
            duration=100.0 * factor,
            outputs={"record_rate_hz": 100.0, "figures": False},
        )
    )
    w = 33
    a, b, c = estimate(base, w), estimate(longer, w), estimate(same_rate, w)
    assert abs(a.recorded_samples - b.recorded_samples) <= 1
    assert abs(a.memory_bytes - b.memory_bytes) <= a.memory_bytes / a.recorded_samples
    assert c.recorded_samples == pytest.approx(factor * a.recorded_samples, rel=1e-3)


def test_a_run_beyond_the_memory_budget_is_refused_before_it_runs(tmp_path):
    path = scenario(tmp_path, duration=2.0)
    out = tmp_path / "out"
    proc = _cli_env(tmp_path, {"SNAKECTL_MEMORY_BUDGET_MB": "0.01"}, "run", str(path), "--out", str(out))
    assert_bad_input(proc, str(path), "outputs.record_rate_hz", "SNAKECTL_MEMORY_BUDGET_MB")
    assert not out.exists()


def test_a_batch_is_refused_whole_when_one_run_is_beyond_the_budget(tmp_path):
    """The small run would fit, the large one would not: neither runs."""
    small = scenario(tmp_path, name="small", duration=0.5)
    large = scenario(
        tmp_path, name="large", duration=50.0, outputs={"record_rate_hz": 1000.0, "figures": False}
    )
    proc = _cli_env(
        tmp_path, {"SNAKECTL_MEMORY_BUDGET_MB": "20"}, "run", str(small), str(large), "--out", "o"
    )
    assert_bad_input(proc, str(large), "outputs.record_rate_hz")
    assert listing(tmp_path / "o") == set()


@pytest.mark.parametrize("raw", ["abc", "-5", "0", "nan"])
def test_a_malformed_budget_is_bad_input(tmp_path, raw):
    path = scenario(tmp_path)
    proc = _cli_env(tmp_path, {"SNAKECTL_MEMORY_BUDGET_MB": raw}, "run", str(path), "--out", "o")
    assert_bad_input(proc, "SNAKECTL_MEMORY_BUDGET_MB")
    assert not (tmp_path / "o").exists()


def test_a_run_within_the_budget_runs(tmp_path):
    path = scenario(tmp_path)
    proc = _cli_env(tmp_path, {"SNAKECTL_MEMORY_BUDGET_MB": "4000"}, "run", str(path), "--out", "o")
    assert_exit(proc, 0)
    s = assert_consistent(tmp_path / "o")
    assert s["completed"] is True


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root")
def test_a_run_that_would_not_fit_on_its_disk_is_refused(tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)]).returncode != 0:
        pytest.skip("tmpfs could not be mounted")
    try:
        path = scenario(tmp_path, duration=20.0, outputs={"record_rate_hz": 1000.0, "figures": False})
        proc = cli(tmp_path, "run", str(path), "--out", str(mnt / "run"))
        assert_bad_input(proc, str(path), "outputs.record_rate_hz", "free there")
        assert listing(mnt) == set()
    finally:
        subprocess.run(["umount", str(mnt)])
