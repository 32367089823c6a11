"""Every shipped scenario meets its own expect: bounds (over its replicates where it has them),
gives the numbers recorded before the package was last restructured (where the CPU model and the
builds are those of the record), and writes a valid, readable recording."""

import json
import platform
import signal
import subprocess
import sys
from pathlib import Path

import llvmlite.binding as llvm
import numpy as np
import pytest
import rerun.chunk as rrc

import snakectl
from snakectl.analysis.checks import check_expectations
from snakectl.io.loading import load_scenario
from snakectl.io.run import run_scenario

from baseline import builds
from conftest import RERUN, RERUN_ENV, ROOT, SCENARIOS

ENV = RERUN_ENV
#: Per scenario, the summary's numbers (completed, stop, initial state, metrics, margins);
#: refactors must keep them bit for bit on the CPU model they were recorded on. A deliberate
#: change of behaviour records them again and says why. History: recorded when the metrics
#: began to be folded in chunk by chunk (the decay rates and the rate-tracking RMS moved by
#: rounding, <= 1e-14 relative; a run stopped on a near-singular shape now includes the sample
#: the stop was detected on); extended, every earlier number unchanged, by the slip of each
#: window of the MuJoCo runs; recorded again on an AMD znver3, where the code before the
#: perturbations gave the same numbers as after, bit for bit, and the robust_* scenarios added;
#: paper_section5_mujoco_fast added with the per-row time scale (every earlier number unchanged),
#: and recorded again when it became the schedule with blends and ramps of the clock (a per-row
#: time scale now reads the unscaled reference through the run's clock; every other number
#: unchanged); recorded again with the pinned builds of constraints.txt (MuJoCo 4.2.0, numba
#: 0.68.1, numpy 2.4.6), which the record now names: every number of every scenario unchanged
#: but robust_terrain's (MuJoCo 4.2 settles the rigid snake on the height field otherwise), and
#: the physics runs' metrics.slip gaining its non_slip verdict; paper_section5_mujoco recorded again
#: when its wheels' frictions came to be drawn within 2 % of 1 (its replicates).
_RECORD = json.loads((Path(__file__).with_name("data") / "scenario_metrics.json").read_text())
BASELINE = _RECORD["scenarios"]
#: numba compiles the kernels for the host CPU (its vector width and FMA decide the last bits), and
#: MuJoCo, numba and numpy change last bits between releases (MuJoCo 4.2 moved the rough-floor run
#: of 4.1), so the numbers are bit for bit those of the CPU model and the builds they were recorded
#: with (``constraints.txt`` installs those builds): elsewhere the comparison is skipped and says
#: what differs (the expect: bounds still hold the results).
RECORDED_ON = _RECORD["recorded_on"]
BASELINE_KEYS = ("completed", "stop_reason", "duration_s", "initial", "metrics", "transversality_along_run")


def host() -> dict:
    """This machine as the record describes its own: CPU model and the builds that set the numbers."""
    return {"machine": platform.machine(), "cpu": llvm.get_host_cpu_name(), "builds": builds()}


def baseline_mismatch() -> str | None:
    """What differs between this machine and the record's (None: the baseline is a real check)."""
    here = host()
    diff = [f"cpu {RECORDED_ON['cpu']} -> {here['cpu']}"] if here["cpu"] != RECORDED_ON["cpu"] else []
    for name, version in RECORDED_ON["builds"].items():
        if here["builds"].get(name) != version:
            diff.append(f"{name} {version} -> {here['builds'].get(name)}")
    return "; ".join(diff) or None


def verify(rrd: Path) -> None:
    res = subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True, env=ENV)
    assert res.returncode == 0, res.stdout + res.stderr


def _diff(a, b, path=""):
    """The first place two JSON values differ, or None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}.{k}: only in {'baseline' if k in a else 'run'}"
            d = _diff(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items, now {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _diff(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{path}: {a!r}, now {b!r}"


def test_every_shipped_scenario_has_a_baseline():
    assert sorted(BASELINE) == sorted(p.stem for p in SCENARIOS)


@pytest.mark.full
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_meets_its_expectations_and_its_baseline(path, tmp_path):
    scen = load_scenario(path, {"outputs.figures": False})
    assert scen.spec.expect, f"{path.name} declares no expect: bounds"
    if scen.spec.replicates > 1:  # bounds on statistics over the seeds: snakectl check's own path
        result = snakectl.check(scen, tmp_path / "replicates", workers=2)
        assert result.status == "completed", result
        assert not result.violations, "\n".join(f"{v.where} {v.message}" for v in result.violations)
        assert len(result.summaries) == scen.spec.replicates >= 8, "a spread needs 8 replicates or more"
        summary = result.summaries[0]  # the scenario's own seed: what `snakectl run` gives
        assert summary is not None and summary["seed"] == scen.spec.seed
        for rrd in (tmp_path / "replicates" / "points").glob("*/recording.rrd"):  # those that stopped
            verify(rrd)
    else:
        summary = run_scenario(scen, tmp_path / "run").summary
        bad = check_expectations(summary, scen.spec.expect)
        assert not bad, "\n".join(f"{v.where} {v.message}" for v in bad)
        verify(tmp_path / "run" / "recording.rrd")
    mismatch = baseline_mismatch()
    if mismatch:
        pytest.skip(f"baseline not compared (recorded elsewhere: {mismatch}): bounds checked only")
    now = json.loads(json.dumps({k: summary[k] for k in BASELINE_KEYS}))
    diff = _diff(BASELINE[scen.spec.name], now)
    assert diff is None, f"{path.name} no longer gives its baseline numbers: {diff}"


def test_the_record_names_the_builds_its_numbers_depend_on():
    assert set(RECORDED_ON) == {"machine", "cpu", "builds"}
    assert set(RECORDED_ON["builds"]) == set(builds())
    assert all(RECORDED_ON["builds"].values())


def test_the_baseline_comparison_sees_a_change_in_the_last_digit():
    a = BASELINE["paper_section5"]
    b = json.loads(json.dumps(a))
    b["metrics"]["windows"][3]["z_decay_rate"] = float(
        np.nextafter(a["metrics"]["windows"][3]["z_decay_rate"], 2)
    )
    assert _diff(a, a) is None
    assert "windows[3].z_decay_rate" in _diff(a, b)


def _logged(rrd: Path, entity: str):
    t, v = [], []
    for chunk in rrc.RrdReader(str(rrd)).store().stream():
        if chunk.entity_path != entity:
            continue
        rb = chunk.to_record_batch()
        if "sim_time" not in rb.schema.names:  # the static series name and colour
            continue
        tcol = next(n for n in rb.schema.names if "sim_time" in n)
        scol = next(n for n in rb.schema.names if n.endswith("scalars") or "Scalars" in n)
        t.append(rb.column(tcol).to_numpy())
        v.append(np.array([x[0] for x in rb.column(scol).to_pylist()]))
    t, v = np.concatenate(t), np.concatenate(v)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def test_recording_reads_back_the_logged_z_norm(tmp_path):
    scen = load_scenario(
        ROOT / "snakectl" / "scenarios" / "paper_section5.yaml", {"duration": 10.0, "outputs.figures": False}
    )
    run_scenario(scen, tmp_path / "run")
    ts = np.load(tmp_path / "run" / "timeseries.npz")
    t_ns, z = _logged(tmp_path / "run" / "recording.rrd", "/plots/z/norm")
    np.testing.assert_array_equal(z, ts["z_norm"])
    np.testing.assert_allclose(t_ns.astype("int64") / 1e9, ts["t"], atol=1e-9)


@pytest.mark.full
def test_sigint_midway_keeps_a_valid_recording_and_says_so(tmp_path):
    """Ctrl-C once the run reports progress: the folder says where it stopped, with a valid
    recording. The test waits for the run's own progress line, not for a guessed time."""
    path = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "snakectl.cli", "run", str(path), "--out", str(out), "--progress", "lines"]
    cmd += ["--set", "time_scale=20", "--set", "outputs.figures=false"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    seen = []
    for line in proc.stderr:  # "started" once compiled, then a line per tenth of the run
        seen.append(line)
        if "% (" in line:
            break
    assert proc.poll() is None, "".join(seen)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    stderr = "".join(seen) + stderr
    assert proc.returncode == 130, stdout + stderr  # 128 + SIGINT, as a shell reports it
    assert "Traceback" not in stderr
    s = json.loads((out / "summary.json").read_text())
    facts = (s["completed"], s["stop_reason"], s["stop_phase"], s["duration_s"])
    assert facts[:3] == (False, "interrupted", "loop"), f"{facts}\n{stderr}"
    assert 0.0 < s["duration_s"] < 3600.0
    assert any("started" in ln for ln in seen), seen
    verify(out / "recording.rrd")
