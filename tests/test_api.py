"""The Python API: snakectl.load_scenario, run, sweep, compare, and the objects they return."""

import json
import os
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pandas as pd
import pytest

import snakectl
from snakectl.api.frame import timeseries_frame
from snakectl.io.errors import ScenarioError

from conftest import ROOT

PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
MUJOCO_FAST = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco_fast.yaml"


def _npz(folder):
    with np.load(folder / "timeseries.npz") as f:
        return {k: f[k] for k in f.files}


def assert_frame_holds_npz(frame: pd.DataFrame, ts: dict) -> None:
    """Every array of timeseries.npz, value for value, at its own instants, in its columns."""
    t = ts["t"]
    assert frame.index.name == "t"
    assert set(t) <= set(frame.index)
    seen = set()
    for key, value in ts.items():
        if key == "t":
            continue
        clock = ts["slip_t"] if key.startswith("slip_") else t
        flat = value.reshape(value.shape[0], -1) if value.ndim > 1 else value[:, None]
        cols = snakectl.api.frame.column_names(key, value.shape[1:])
        assert len(cols) == flat.shape[1]
        got = frame.loc[clock, cols].to_numpy()
        np.testing.assert_array_equal(got, flat, err_msg=key)  # NaN where the run wrote NaN
        seen.update(cols)
    assert seen == set(frame.columns)


@pytest.mark.full
def test_the_acceptance_one_liner_prints_the_cli_figure(tmp_path):
    cwd = tmp_path  # a folder of the user's: the shipped scenario is named
    one = (
        "import snakectl; r = snakectl.run(snakectl.load_scenario('paper_section5')); "
        "print(r.metrics['z_norm_max'])"
    )
    api = subprocess.run([sys.executable, "-c", one], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert api.returncode == 0, api.stderr
    figure = float(api.stdout.strip().splitlines()[-1])
    cli = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "run", "paper_section5", "--out", "cli"],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert cli.returncode == 0, cli.stderr
    assert f"max ||z|| = {figure:.4g};" in cli.stdout
    # the same run: the CLI's summary holds the very number the API printed
    assert json.loads((cwd / "cli" / "summary.json").read_text())["metrics"]["z_norm_max"] == figure
    assert (cwd / "runs" / "paper_section5" / "recording.rrd").is_file()  # the CLI's default folder


def test_run_timeseries_holds_every_signal_of_the_npz_with_units(tmp_path):
    r = snakectl.run(snakectl.load_scenario(PAPER, duration=8.0), out=tmp_path / "run")
    assert r.completed and r.folder == tmp_path / "run"
    ts = _npz(r.folder)
    frame = r.timeseries
    assert_frame_holds_npz(frame, ts)
    np.testing.assert_array_equal(frame.index.to_numpy(), ts["t"])
    assert frame["g[0]"].dtype == np.float64
    units = frame.attrs["units"]
    assert units["g[0]"] == "m" and units["g[2]"] == "rad" and units["phi_dot_cmd[1]"] == "rad/s"
    assert units["alpha[0]"] == "rad" and units["alpha[9]"] == "-" and units["v[1]"] == "rad/s"
    assert None not in units.values(), [c for c, u in units.items() if u is None]
    # Run.load reads the same folder into the same objects
    again = snakectl.Run.load(r.folder)
    assert again.summary == r.summary and again.metrics == r.metrics
    pd.testing.assert_frame_equal(again.timeseries, frame)


@pytest.mark.full
def test_a_physics_run_frame_holds_the_slip_log_on_its_own_clock(tmp_path):
    r = snakectl.run(snakectl.load_scenario(MUJOCO_FAST, duration=6.0), out=tmp_path / "mj", record=False)
    ts = _npz(r.folder)
    assert "slip_force" in ts and ts["slip_force"].ndim == 3
    frame = r.timeseries
    assert_frame_holds_npz(frame, ts)
    assert "slip_force[5,2]" in frame.columns and frame.attrs["units"]["slip_force[5,2]"] == "N"
    assert frame.attrs["units"]["slip_qpos[0]"] == "m" and frame.attrs["units"]["slip_qpos[14]"] == "rad"
    assert None not in frame.attrs["units"].values()
    # record=False: summary and time series only
    assert (
        r.recording is None
        and r.figures == []
        and sorted(p.name for p in r.folder.iterdir())
        == [
            "summary.json",
            "timeseries.npz",
        ]
    )


def test_the_frame_of_two_clocks_that_do_not_share_instants_is_on_their_union():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    ts = {
        "t": t,
        "g": np.arange(12.0).reshape(4, 3),
        "slip_t": np.array([0.05, 0.1, 0.25]),
        "slip_normal": np.arange(6.0).reshape(3, 2),
    }
    frame = timeseries_frame(ts, {"g": ["m", "m", "rad"], "slip_normal": "N"})
    np.testing.assert_array_equal(frame.index, [0.0, 0.05, 0.1, 0.2, 0.25, 0.3])
    assert_frame_holds_npz(frame, ts)
    assert np.isnan(frame.loc[0.05, "g[0]"]) and np.isnan(frame.loc[0.0, "slip_normal[0]"])
    assert frame.attrs["units"] == {
        "t": "s",
        "g[0]": "m",
        "g[1]": "m",
        "g[2]": "rad",
        "slip_t": None,  # no unit given for it here
        "slip_normal[0]": "N",
        "slip_normal[1]": "N",
    }


def test_load_scenario_takes_dotted_overrides_and_a_plant_type():
    scen = snakectl.load_scenario(PAPER, duration=5.0, **{"controller.k_g": 2, "initial.g[0]": -0.5})
    assert scen.spec.controller.k_g == 2.0 and scen.duration == 5.0 and scen.spec.initial.g[0] == -0.5
    mj = snakectl.load_scenario(PAPER, plant="mujoco", control_mode="zoh", control_rate_hz=250, time_scale=32)
    assert mj.spec.plant.type == "mujoco"


def test_a_bad_override_raises_the_one_exception_with_file_key_and_fix():
    with pytest.raises(snakectl.ScenarioError) as info:
        snakectl.load_scenario(PAPER, **{"controller.k_gg": 2})
    assert info.value.key == "controller.k_gg" and "k_g" in info.value.fix
    assert str(info.value) == info.value.message and str(PAPER) in str(info.value)


def test_the_exception_message_is_the_cli_paragraph(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PAPER.read_text().replace("k_g: 1.0", "k_g: -1.0"))
    with pytest.raises(ScenarioError) as info:
        snakectl.load_scenario(bad)
    cli = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "validate", str(bad)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert cli.returncode == 2 and "Traceback" not in cli.stderr
    assert cli.stderr.strip() == info.value.message
    with pytest.raises(ScenarioError) as missing:
        snakectl.load_scenario(tmp_path / "nowhere.yaml")
    assert "nowhere.yaml" in str(missing.value)


def test_run_refuses_an_empty_folder_name_and_show_prints_paths_outside_a_notebook(tmp_path, capsys):
    with pytest.raises(ScenarioError):
        snakectl.run(PAPER, out="  ")
    r = snakectl.run(snakectl.load_scenario(PAPER, duration=2.0), out=tmp_path / "r")
    r.show()
    out = capsys.readouterr().out
    assert "fig2_z_norm.png" in out and "recording.rrd" in out and "rerun " in out
    assert "paper_section5 (kinematic); completed; t = 2.000 s" in repr(r)


def test_compare_returns_figures_a_recording_and_the_metrics_side_by_side(tmp_path):
    a = snakectl.run(snakectl.load_scenario(PAPER, duration=6.0), out=tmp_path / "a")
    b = snakectl.run(
        snakectl.load_scenario(PAPER, duration=6.0, **{"controller.k_g": 2.0}), out=tmp_path / "b"
    )
    c = snakectl.compare([a, str(b.folder)], out=tmp_path / "cmp")
    assert [p.name for p in c.figures] == [
        "compare_z.png",
        "compare_errors.png",
        "compare_shape.png",
        "compare_slip.png",
    ]
    assert all(p.stat().st_size > 10_000 for p in c.figures) and c.recording.stat().st_size > 0
    m = c.metrics
    assert list(m.index) == [str(a.folder), str(b.folder)]
    assert m.loc[str(a.folder), "z_norm_max"] == a.metrics["z_norm_max"]
    assert m.loc[str(b.folder), "position_error_max_m"] == b.metrics["position_error_max_m"]
    with pytest.raises(ScenarioError, match="two runs or more"):
        snakectl.compare([a])
    quiet = snakectl.run(snakectl.load_scenario(PAPER, duration=2.0), out=tmp_path / "q", record=False)
    with pytest.raises(ScenarioError, match="no recording"):
        snakectl.compare([a, quiet], out=tmp_path / "cmp2")


@pytest.mark.full
def test_sweep_returns_the_results_table(tmp_path):
    study = tmp_path / "k_g.yaml"
    study.write_text(
        f"name: api_k_g\nbase: {PAPER}\nset:\n  duration: 4.0\n  outputs.figures: false\n"
        "grid:\n  controller.k_g: [0.5, 2.0]\n"
    )
    s = snakectl.sweep(study, workers=1, out=tmp_path / "study")
    assert s.status == "completed" and s.completed
    res = s.results
    assert list(res["controller.k_g"]) == [0.5, 2.0] and res["completed"].all()
    pd.testing.assert_frame_equal(res, snakectl.Study.load(tmp_path / "study").results)
    table = pd.read_parquet(tmp_path / "study" / "results.parquet")
    assert list(res["metrics.z_norm_max"]) == list(table["metrics.z_norm_max"])
    assert not [c for c in res.columns if c.startswith("timeseries_units")]  # a file's, not a result
    point = s.run(res.index[1])
    assert point.metrics["z_norm_max"] == res["metrics.z_norm_max"].iloc[1]
    with pytest.raises(ScenarioError, match="at least 1"):
        snakectl.sweep(study, workers=0)
    with pytest.raises(ScenarioError, match="means nothing"):
        snakectl.sweep(study, workers=2, scheduler="tcp://127.0.0.1:9")


def _listeners(pid: int) -> list[str]:
    out = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True).stdout
    return [line.split()[3] for line in out.splitlines() if f"pid={pid}," in line]


def test_the_web_viewer_serves_a_recording_on_loopback_only(tmp_path):
    from snakectl.api import display

    r = snakectl.run(snakectl.load_scenario(PAPER, duration=2.0), out=tmp_path / "r")
    server = display.web_viewer(r.recording)
    try:
        assert server.running and display.web_viewer(r.recording) is server  # one per recording
        assert server.url.startswith(
            f"http://127.0.0.1:{server.http_port}?url=rerun%2Bhttp%3A%2F%2F127.0.0.1"
        )
        with urllib.request.urlopen(f"http://127.0.0.1:{server.http_port}/", timeout=10) as page:
            assert page.status == 200 and b"Rerun" in page.read()
        if os.path.exists("/usr/bin/ss") or os.path.exists("/bin/ss"):
            bound = _listeners(server._proc.pid)
            assert bound and all(a.startswith("127.0.0.1:") for a in bound), bound
        with socket.socket() as s:
            assert s.connect_ex(("127.0.0.1", server.grpc_port)) == 0
    finally:
        display.stop_viewers()
    assert not server.running


def test_a_bad_keyword_is_blamed_on_the_keyword_and_plant_applies_first():
    with pytest.raises(ScenarioError) as info:
        snakectl.load_scenario(PAPER, duration=-1)
    assert "(from the keyword duration=-1)" in str(info.value) and info.value.key == "duration"
    # plant= replaces the plant first, as --plant does, whatever the keywords' order
    common = {"control_mode": "zoh", "control_rate_hz": 250, "time_scale": 32}
    after = snakectl.load_scenario(PAPER, **{"plant.friction": 0.5}, plant="mujoco", **common)
    before = snakectl.load_scenario(PAPER, plant="mujoco", **{"plant.friction": 0.5}, **common)
    assert after.spec.plant.friction == before.spec.plant.friction == 0.5
    # the mapping form, as the command line passes its --set
    assert snakectl.load_scenario(PAPER, {"controller.k_g": 3.0}).spec.controller.k_g == 3.0


def test_ctrl_c_writes_the_folder_then_interrupts(tmp_path):
    scen = snakectl.load_scenario(PAPER, duration=4.0)
    calls = []

    def interrupt(k, n):
        calls.append(k)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt, match="interrupted"):
        snakectl.run(scen, out=tmp_path / "a", progress=interrupt)
    stopped = snakectl.Run.load(tmp_path / "a")
    assert not stopped.completed and stopped.summary["stop_reason"] == "interrupted"
    calls.clear()
    kept = snakectl.run(scen, out=tmp_path / "b", progress=interrupt, on_interrupt="return")
    assert not kept.completed and kept.summary["stop_reason"] == "interrupted"
    assert len(kept.timeseries) > 0  # what it recorded before the interrupt


def test_a_study_stopped_before_any_point_and_a_run_without_samples_read_as_empty(tmp_path):
    (tmp_path / "study.json").write_text(json.dumps({"study": "s", "status": "interrupted", "counts": {}}))
    s = snakectl.Study.load(tmp_path)
    assert len(s.results) == 0 and "completed" in s.results.columns and len(s.failed) == 0
    assert not s.completed and "sweep interrupted" in repr(s)
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"scenario": "x", "completed": False, "files": []}))
    r = snakectl.Run.load(run)
    assert r.timeseries.empty and r.metrics == {} and r.recording is None


def test_a_web_viewer_follows_a_rewritten_recording_and_dies_with_its_process(tmp_path):
    from snakectl.api import display

    scen = snakectl.load_scenario(PAPER, duration=1.0)
    r = snakectl.run(scen, out=tmp_path / "r")
    try:
        first = display.web_viewer(r.recording)
        snakectl.run(scen, out=tmp_path / "r")  # the same folder, written again
        second = display.web_viewer(r.recording)
        assert second is not first and not first.running and second.running
    finally:
        display.stop_viewers()
    code = (
        "import os, sys; from snakectl.api import display; "
        f"s = display.web_viewer({str(r.recording)!r}); print(s._proc.pid, flush=True); "
        "os._exit(0)"  # no atexit: as a killed kernel dies
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    pid = int(proc.stdout.split()[0])
    for _ in range(50):
        if not os.path.exists(f"/proc/{pid}") or "Z" in open(f"/proc/{pid}/stat").read().split()[2]:
            break
        time.sleep(0.2)
    else:
        os.kill(pid, 9)
        raise AssertionError("the web viewer outlived the process that started it")
