"""From a scenario to a run folder: contents, determinism, and a run that stops early."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from snakectl.core import signals
from snakectl.core.stop import StopReason
from snakectl.io.loading import load_scenario
from snakectl.io.run import run_scenario, simulate_scenario

from conftest import RERUN, RERUN_ENV

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"


def short_paper(tmp_path, duration=8.0, **extra):
    data = yaml.safe_load(PAPER.read_text())
    data["duration"] = duration
    data["outputs"]["figures"] = False
    data.update(extra)
    p = tmp_path / "short.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_same_scenario_gives_identical_metrics(tmp_path):
    path = short_paper(tmp_path)
    a = run_scenario(load_scenario(path), tmp_path / "a").summary
    b = run_scenario(load_scenario(path), tmp_path / "b").summary
    assert a["metrics"] == b["metrics"]
    assert a["initial"] == b["initial"]
    ta = np.load(tmp_path / "a" / "timeseries.npz")
    tb = np.load(tmp_path / "b" / "timeseries.npz")
    for k in ta.files:
        np.testing.assert_array_equal(ta[k], tb[k])


def test_timeseries_agree_with_the_run_in_memory(tmp_path):
    path = short_paper(tmp_path, control_mode="zoh")
    out = run_scenario(load_scenario(path), tmp_path / "run")
    ts = np.load(tmp_path / "run" / "timeseries.npz")
    res = out.result
    idx = np.searchsorted(res.t, ts["t"])
    np.testing.assert_array_equal(ts["z_norm"], res.z_norm[idx])
    np.testing.assert_array_equal(ts["g"], res.g[idx])
    assert ts["t"][-1] == res.t[-1]
    assert out.summary["metrics"]["z_norm_max"] == float(res.z_norm.max())
    assert np.all(ts["sigma_min_H"] > 0) and np.all(ts["tf_gap"] > 0)


def test_a_run_that_stops_keeps_its_record_and_says_why(tmp_path):
    """A stop margin wider than the paper run's closest approach (0.35 rad) stops it midway."""
    path = short_paper(tmp_path, duration=20.0, stop={"singular_margin": 0.6})
    res = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "run", str(path), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["completed"] is False
    assert s["stop_reason"] == "near_singular_shape"
    assert 0.0 < s["duration_s"] < 20.0
    assert str(round(s["duration_s"], 2))[:3] in s["stop_message"]
    ts = np.load(tmp_path / "r" / "timeseries.npz")
    assert ts["t"][-1] == s["duration_s"]
    # the last sample is the one the stop was detected on: its shape is inside the margin, the
    # controller was not evaluated there, and the metrics include it
    phi = ts["phi"][-1]
    assert abs(phi[0] - phi[1]) < 0.6 or max(abs(phi)) > np.pi - 0.6
    assert np.all(np.isfinite(ts["z_norm"][:-1])) and np.isnan(ts["z_norm"][-1])
    m = s["metrics"]
    assert m["phi_gap_min_rad"] <= abs(phi[0] - phi[1]) and m["phi_abs_max_rad"] >= max(abs(phi))


def test_check_names_a_violated_bound_and_fails(tmp_path):
    path = short_paper(tmp_path, duration=2.0)
    import yaml as _yaml

    data = _yaml.safe_load(path.read_text())
    data["expect"] = [{"metric": "z_norm_max", "max": 1e-6}, {"metric": "completed", "equals": True}]
    path.write_text(_yaml.safe_dump(data))
    res = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "check", str(path), "--out", str(tmp_path / "c")],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 1, res.stdout + res.stderr
    assert "VIOLATED" in res.stdout and "z_norm_max" in res.stdout
    assert "completed" not in res.stdout.split("VIOLATED", 1)[1].split("\n")[0]  # the other bound held
    ok = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "validate", str(path)], capture_output=True, text=True
    )
    assert ok.returncode == 0 and "valid" in ok.stdout


def test_a_stopped_run_keeps_a_valid_recording(tmp_path):
    path = short_paper(tmp_path, duration=20.0, stop={"singular_margin": 0.6})
    subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "run", str(path), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
    )
    res = subprocess.run(
        [RERUN, "rrd", "verify", str(tmp_path / "r" / "recording.rrd")],
        capture_output=True,
        text=True,
        env=RERUN_ENV,
    )
    assert res.returncode == 0, res.stdout + res.stderr


def test_a_run_whose_controller_diverges_ends_with_a_summary(tmp_path):
    """eps = 0.25 with k_g = 2 on a 1 kHz hold asks for rates the hold cannot follow: alpha grows
    until H overflows. The run must stop as non-finite and still write its summary, its margins
    NaN where H is not finite (it once raised LinAlgError while writing the time series)."""
    root = Path(__file__).resolve().parents[1]
    scen = load_scenario(
        root / "snakectl" / "scenarios" / "paper_section5.yaml",
        {"controller.tf.eps": 0.25, "controller.k_g": 2.0, "outputs.figures": False},
    )
    s = run_scenario(scen, tmp_path / "run", artifacts="none").summary
    assert not s["completed"] and s["stop_reason"] == "non_finite", s["stop_message"]
    assert (tmp_path / "run" / "summary.json").is_file() and not (tmp_path / "run" / "recording.rrd").exists()
    ts = np.load(tmp_path / "run" / "timeseries.npz")
    sig = ts["sigma_min_H"]
    # where the divergence first shows among the recorded samples depends on the CPU's last bits
    # and the libraries' builds (on some, alpha overflows; on others the commands do first, and
    # the last sample's alpha is finite but far off S^1 x SO(3), Q ~ 1e11): the margins are NaN
    # wherever alpha is not finite, finite wherever alpha is a finite point of S^1 x SO(3), and
    # NaN elsewhere only where alpha has left SO(3)
    alpha_all = ts["alpha"]
    bad = ~np.isfinite(alpha_all).all(axis=1)
    q = np.where(bad[:, None], 0.0, alpha_all)[:, 1:].reshape(-1, 3, 3)
    off = np.abs(np.einsum("kji,kjl->kil", q, q) - np.eye(3)).max(axis=(1, 2)) > 1e-6
    assert np.isfinite(sig[:10]).all()
    assert np.isnan(sig[bad]).all()
    assert np.isfinite(sig[~bad & ~off]).all()
    assert not (np.isnan(sig) & ~bad & ~off).any()
    alpha = ts["alpha"][:20].copy()
    alpha[5] = np.inf
    alpha[7, 3] = np.nan
    forced = scen.build_controller().series({"alpha": alpha}, ts["eta_r"][:20])["sigma_min_H"]
    assert np.isnan(forced[[5, 7]]).all()
    keep = np.setdiff1d(np.arange(20), [5, 7])
    np.testing.assert_array_equal(forced[keep], sig[keep])


def test_artifacts_failed_records_only_a_run_that_did_not_complete(tmp_path):
    root = Path(__file__).resolve().parents[1]
    ok = load_scenario(root / "snakectl" / "scenarios" / "paper_section5.yaml", {"duration": 2.0})
    s = run_scenario(ok, tmp_path / "ok", artifacts="failed").summary
    assert s["completed"] and s["files"] == ["timeseries.npz"]
    assert sorted(p.name for p in (tmp_path / "ok").iterdir()) == ["summary.json", "timeseries.npz"]
    bad = load_scenario(
        root / "snakectl" / "scenarios" / "paper_section5.yaml",
        {
            "duration": 2.0,
            "control_rate_hz": 10.0,
            "outputs.record_rate_hz": 10.0,
            "controller.k_g": 30.0,
            "controller.k_eta": 30.0,
        },
    )
    s = run_scenario(bad, tmp_path / "bad", artifacts="failed").summary
    assert (
        not s["completed"]
        and "recording.rrd" in s["files"]
        and (tmp_path / "bad" / "recording.rrd").is_file()
    )


#: The three loops a run can take: the continuous RK4 loop, the compiled zero-order hold, and
#: the Python zero-order hold (which a perturbation channel selects).
EVERY_LOOP = pytest.mark.parametrize(
    "overrides",
    [
        {"control_mode": "continuous"},
        {"control_mode": "zoh"},
        {"control_mode": "zoh", "perturbations": {"sensor_noise": {"std": {"x": 1e-3}}}},
    ],
    ids=["continuous", "zoh_compiled", "zoh_python"],
)


@EVERY_LOOP
def test_a_signal_whose_exception_was_swallowed_still_stops_the_loop(overrides):
    """A stop signal whose handler ran inside a C library's call into Python can have its
    exception cleared there: the handler noted it, nothing was raised. The loops look at what
    was noted between chunks and stop as interrupted instead of running to the end."""
    scen = load_scenario(
        PAPER, {"duration": 20.0, "control_rate_hz": 1000.0, "outputs.figures": False, **overrides}
    )
    previous = signals.install()
    try:

        def progress(k, n):
            if k > n // 4 and not signals.received()[len(before) :]:
                with signals.deferred():  # noted, not raised: as if swallowed
                    os.kill(os.getpid(), signal.SIGINT)

        before = signals.received()
        result = simulate_scenario(scen, progress=progress)[0]
    finally:
        signals.restore(previous)
    assert not result.completed and result.stop_reason == StopReason.INTERRUPTED, result.stop_message
    assert 0.25 * 20.0 < result.t[-1] < 20.0


@EVERY_LOOP
def test_a_signal_rewrapped_as_another_exception_stops_the_loop_as_interrupted(overrides):
    """A library that turns the signal's KeyboardInterrupt into an error of its own (a callback's
    exception re-raised as RuntimeError) still interrupted the run: the loop stops as
    interrupted and keeps what it recorded, instead of failing with no result."""
    scen = load_scenario(
        PAPER, {"duration": 20.0, "control_rate_hz": 1000.0, "outputs.figures": False, **overrides}
    )
    previous = signals.install()
    try:

        def progress(k, n):
            if k > n // 4:
                with signals.deferred():
                    os.kill(os.getpid(), signal.SIGINT)
                raise RuntimeError("a callback failed: KeyboardInterrupt")

        result = simulate_scenario(scen, progress=progress)[0]
    finally:
        signals.restore(previous)
    assert not result.completed and result.stop_reason == StopReason.INTERRUPTED, result.stop_message
    assert 0.25 * 20.0 < result.t[-1] < 20.0


def test_an_error_without_a_signal_is_not_taken_for_an_interruption():
    """The same error with no signal behind it is a defect: it propagates."""
    scen = load_scenario(PAPER, {"duration": 2.0, "outputs.figures": False})

    def progress(k, n):
        raise RuntimeError("a defect in a callback")

    with pytest.raises(RuntimeError, match="a defect"):
        simulate_scenario(scen, progress=progress)
