"""Every shipped scenario meets its own expect: bounds; its recording is valid and readable."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk as rrc

from snakectl.checks import check_expectations
from snakectl.runner import run_scenario
from snakectl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
RERUN = str(Path(sys.executable).with_name("rerun"))
ENV = dict(os.environ, RERUN_ANALYTICS="0")


def verify(rrd: Path) -> None:
    res = subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True, env=ENV)
    assert res.returncode == 0, res.stdout + res.stderr


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_meets_its_expectations(path, tmp_path):
    scen = load_scenario(path, {"outputs.figures": False})
    assert scen.spec.expect, f"{path.name} declares no expect: bounds"
    outcome = run_scenario(scen, tmp_path / "run")
    bad = check_expectations(outcome.summary, scen.spec.expect)
    assert not bad, "\n".join(f"{v.where} {v.message}" for v in bad)
    verify(tmp_path / "run" / "recording.rrd")


def _logged(rrd: Path, entity: str):
    t, v = [], []
    for chunk in rrc.RrdReader(str(rrd)).store().stream():
        if chunk.entity_path != entity:
            continue
        rb = chunk.to_record_batch()
        tcol = next(n for n in rb.schema.names if "sim_time" in n)
        scol = next(n for n in rb.schema.names if n.endswith("scalars") or "Scalars" in n)
        t.append(rb.column(tcol).to_numpy())
        v.append(np.array([x[0] for x in rb.column(scol).to_pylist()]))
    t, v = np.concatenate(t), np.concatenate(v)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def test_recording_reads_back_the_logged_z_norm(tmp_path):
    scen = load_scenario(
        ROOT / "scenarios" / "paper_section5.yaml", {"duration": 10.0, "outputs.figures": False}
    )
    run_scenario(scen, tmp_path / "run")
    ts = np.load(tmp_path / "run" / "timeseries.npz")
    t_ns, z = _logged(tmp_path / "run" / "recording.rrd", "/plots/z/norm")
    np.testing.assert_array_equal(z, ts["z_norm"])
    np.testing.assert_allclose(t_ns.astype("int64") / 1e9, ts["t"], atol=1e-9)


def test_sigint_midway_keeps_a_valid_recording_and_says_so(tmp_path):
    path = ROOT / "scenarios" / "paper_section5.yaml"
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "snakectl.cli",
            "run",
            str(path),
            "--out",
            str(out),
            "--set",
            "time_scale=20",
            "--set",
            "outputs.figures=false",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    time.sleep(20.0)  # set-up takes up to about 10 s; the 3600 s run then needs about 35 s of loop
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stdout + stderr
    assert "Traceback" not in stderr
    import json

    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] is False and s["stop_reason"] == "interrupted"
    assert 0.0 < s["duration_s"] < 3600.0
    verify(out / "recording.rrd")
