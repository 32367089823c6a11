"""What a MuJoCo recording shows is the simulation: bodies from MuJoCo's qpos, contact arrows at
the wheels, the kinematic replay; a video run's MP4; the comparison of runs; the live view.

Each recording is read back with rerun's own reader (``rerun.chunk.RrdReader``)."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk as rrc
from scipy.spatial.transform import Rotation

from snakectl.io.loading import load_scenario
from snakectl.io.recording import ARROW_MAX_M, FORCE_SCALE_M_PER_N
from snakectl.io.run import run_scenario

from conftest import RERUN, RERUN_ENV, ROOT

pytestmark = pytest.mark.full

MUJOCO = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco.yaml"
KINEMATIC = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"


def _columns(rrd: Path, entity: str) -> dict:
    """Every column of an entity's temporal chunks, concatenated and sorted by sim_time."""
    parts: dict[str, list] = {}
    for chunk in rrc.RrdReader(str(rrd)).store().stream():
        if chunk.entity_path != entity:
            continue
        rb = chunk.to_record_batch()
        if "sim_time" not in rb.schema.names:  # static: colours, radii, names
            continue
        for name in rb.schema.names:
            parts.setdefault(name, []).extend(rb.column(name).to_pylist())
    if "sim_time" in parts:
        order = np.argsort([t.total_seconds() for t in parts["sim_time"]], kind="stable")
        parts = {k: [v[i] for i in order] for k, v in parts.items()}
    return parts


def _entities(rrd: Path) -> set[str]:
    return {chunk.entity_path for chunk in rrc.RrdReader(str(rrd)).store().stream()}


@pytest.fixture(scope="module")
def liftoff_run(tmp_path_factory) -> Path:
    """The paper's scenario on MuJoCo at its own speed: wheels lift off, the snake nearly tips."""
    out = tmp_path_factory.mktemp("mujoco") / "run"
    run_scenario(load_scenario(MUJOCO, {"duration": 7.0, "outputs.figures": False}), out)
    return out


def test_mujoco_bodies_are_drawn_from_the_simulation_with_liftoff(liftoff_run):
    """The mid body's transform in the recording is MuJoCo's free joint, sample for sample: its
    height and tilt change on this run (a drawing from (g, phi) would keep both constant)."""
    summary = json.loads((liftoff_run / "summary.json").read_text())
    assert summary["metrics"]["slip"]["liftoff_fraction_max"] > 0.05  # the run does lift off
    ts = np.load(liftoff_run / "timeseries.npz")
    cols = _columns(liftoff_run / "recording.rrd", "/world/physics/joints/root")
    assert cols["Transform3D:child_frame"][0] == ["mujoco/mid"]
    xyz = np.array([v[0] for v in cols["Transform3D:translation"]])
    quat = np.array([v[0] for v in cols["Transform3D:quaternion"]])  # xyzw
    t = np.array([v.total_seconds() for v in cols["sim_time"]])
    np.testing.assert_allclose(t, ts["slip_t"], atol=1e-6)
    np.testing.assert_allclose(xyz, ts["slip_qpos"][:, :3], atol=1e-6)
    height = xyz[:, 2]
    tilt = np.degrees(np.arccos(np.clip(Rotation.from_quat(quat).apply([0.0, 0.0, 1.0])[:, 2], -1, 1)))
    assert np.ptp(height) > 0.01, np.ptp(height)  # m: the mid axle rises as wheels leave the floor
    assert tilt.max() > 2.0 and tilt[0] < 0.1, (tilt[0], tilt.max())  # degrees
    # the wheels spin: their hinge transforms turn
    wheel = _columns(liftoff_run / "recording.rrd", "/world/physics/joints/wheel_mid_left")
    angles = Rotation.from_quat(np.array([v[0] for v in wheel["Transform3D:quaternion"]])).magnitude()
    assert angles.max() > 1.0
    # no kinematic reconstruction of the snake besides the simulation's own bodies
    assert "/world/snake/mid" not in _entities(liftoff_run / "recording.rrd")


def test_contact_arrows_sit_at_the_wheels_with_the_logged_forces(liftoff_run):
    """Per sample, one normal-force arrow per wheel in contact, from the point below the wheel's
    centre, as long as FORCE_SCALE_M_PER_N times the floor's force on it (at most ARROW_MAX_M,
    along the force)."""
    ts = np.load(liftoff_run / "timeseries.npz")
    rrd = liftoff_run / "recording.rrd"
    normal = _columns(rrd, "/world/contacts/normal_force")
    friction = _columns(rrd, "/world/contacts/friction_force")
    slip = _columns(rrd, "/world/contacts/slip_velocity")
    force = ts["slip_force"]
    in_contact = np.any(force != 0.0, axis=2)
    counts = [len(v) for v in normal["Arrows3D:vectors"]]
    assert counts == list(in_contact.sum(axis=1))
    assert min(counts) < 6 < max(counts) + 1  # wheels leave the floor during the run
    some = [i for i, c in enumerate(counts) if c > 0]
    for i in (some[0], some[len(some) // 2], some[-1]):
        f = force[i][in_contact[i]]
        vec = np.array(normal["Arrows3D:vectors"][i])
        np.testing.assert_allclose(
            vec[:, 2], np.minimum(FORCE_SCALE_M_PER_N * f[:, 2], ARROW_MAX_M), rtol=1e-5
        )
        np.testing.assert_array_equal(vec[:, :2], 0.0)
        tang = np.array(friction["Arrows3D:vectors"][i])
        ft = FORCE_SCALE_M_PER_N * np.column_stack([f[:, :2], np.zeros(len(f))])
        ft *= np.minimum(1.0, ARROW_MAX_M / np.maximum(np.linalg.norm(ft, axis=1, keepdims=True), 1e-300))
        np.testing.assert_allclose(tang, ft, atol=1e-6)
        origins = np.array(normal["Arrows3D:origins"][i])
        assert np.all(np.abs(origins[:, 2]) < 0.06)  # at the floor below a wheel, not in the air
    lengths = np.concatenate([np.linalg.norm(np.array(v), axis=1) for v in normal["Arrows3D:vectors"] if v])
    assert lengths.max() <= ARROW_MAX_M * (1 + 1e-6)
    assert sum(len(v) for v in slip["Arrows3D:vectors"]) == sum(counts)
    # the kinematic replay's ghost is there, one backbone per sample
    ghost = _columns(rrd, "/world/replay/snake")
    assert len(ghost["LineStrips3D:strips"]) == len(ts["slip_t"])


def test_a_kinematic_recording_keeps_its_drawing(tmp_path):
    out = tmp_path / "run"
    run_scenario(load_scenario(KINEMATIC, {"duration": 5.0, "outputs.figures": False}), out)
    entities = _entities(out / "recording.rrd")
    assert {"/world/snake/mid", "/world/snake/wheels", "/plots/log_z/log10_norm"} <= entities
    assert not any(e.startswith("/world/physics") for e in entities)
    ts = np.load(out / "timeseries.npz")
    log_z = _columns(out / "recording.rrd", "/plots/log_z/log10_norm")
    np.testing.assert_allclose([v[0] for v in log_z["Scalars:scalars"]], np.log10(ts["z_norm"]), rtol=1e-12)


def test_a_video_run_writes_an_mp4_of_duration_x_fps_frames(tmp_path):
    """2 s at 12.5 fps: 25 frames that decode, and the recording (with the video) verifies."""
    import imageio_ffmpeg

    out = tmp_path / "run"
    overrides = {
        "duration": 2.0,
        "outputs.figures": False,
        "outputs.video.enabled": True,
        "outputs.video.fps": 12.5,
        "outputs.video.width": 160,
        "outputs.video.height": 128,
    }
    outcome = run_scenario(load_scenario(MUJOCO, overrides), out)
    assert outcome.summary["video"]["frames"] == 25
    reader = imageio_ffmpeg.read_frames(str(out / "video.mp4"))
    meta = next(reader)
    frames = list(reader)
    assert len(frames) == 25 and meta["size"] == (160, 128)
    # frames differ: the snake moves under the following camera
    a = np.frombuffer(frames[0], np.uint8).astype(int)
    b = np.frombuffer(frames[-1], np.uint8).astype(int)
    assert np.mean(np.abs(a - b)) > 0.5
    verify = subprocess.run(
        [RERUN, "rrd", "verify", str(out / "recording.rrd")], capture_output=True, text=True, env=RERUN_ENV
    )
    assert verify.returncode == 0, verify.stderr
    refs = _columns(out / "recording.rrd", "/video")
    assert len(refs["sim_time"]) == 25
    assert "video.mp4" in outcome.summary["files"]


def test_video_needs_the_mujoco_plant(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakectl.cli",
            "validate",
            str(KINEMATIC),
            "--set",
            "outputs.video.enabled=true",
        ],
        capture_output=True,
        text=True,
        env=RERUN_ENV,
    )
    assert proc.returncode == 2 and "outputs.video" in proc.stderr and "Traceback" not in proc.stderr


def test_compare_overlays_runs_and_keeps_each_recording(tmp_path, liftoff_run):
    kin = tmp_path / "kin"
    run_scenario(load_scenario(KINEMATIC, {"duration": 7.0, "outputs.figures": False}), kin)
    out = tmp_path / "cmp"
    proc = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "compare", str(kin), str(liftoff_run), "--out", str(out)],
        capture_output=True,
        text=True,
        env=RERUN_ENV,
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("compare_z.png", "compare_errors.png", "compare_shape.png", "compare_slip.png"):
        assert (out / name).stat().st_size > 10_000
    ids = {json.loads((d / "summary.json").read_text())["recording_id"] for d in (kin, liftoff_run)}
    recordings = rrc.RrdReader(str(out / "compare.rrd")).recordings()
    assert {r.recording_id for r in recordings} == ids
    bad = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "compare", str(kin), str(tmp_path / "missing")],
        capture_output=True,
        text=True,
        env=RERUN_ENV,
    )
    assert bad.returncode == 2 and "no such folder" in bad.stderr and "Traceback" not in bad.stderr
    (tmp_path / "empty").mkdir()
    (tmp_path / "a_file").write_text("x")
    for args, said in (
        ([str(kin), str(tmp_path / "empty")], "summary.json"),
        ([str(kin), str(liftoff_run), "--out", str(tmp_path / "a_file")], "not a folder"),
        ([str(kin), str(liftoff_run), "--out", str(kin)], "run folder"),
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "snakectl.cli", "compare", *args],
            capture_output=True,
            text=True,
            env=RERUN_ENV,
        )
        assert proc.returncode == 2 and said in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    twice = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "compare", str(kin), str(kin), "--out", str(tmp_path / "c2")],
        capture_output=True,
        text=True,
        env=RERUN_ENV,
    )
    assert twice.returncode == 2 and "recording_id" in twice.stderr
    assert not (tmp_path / "c2").exists()  # refused before anything was written


def _no_display_env():
    return {k: v for k, v in RERUN_ENV.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def test_view_without_a_display_exits_2_and_points_to_the_recording():
    proc = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "view", str(MUJOCO)],
        capture_output=True,
        text=True,
        env=_no_display_env(),
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert "no display" in proc.stderr and "recording.rrd" in proc.stderr and "--serve-web" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_view_with_an_unreachable_display_exits_2_too():
    """A DISPLAY that names no X server: MuJoCo's viewer would end the process itself."""
    env = {**_no_display_env(), "DISPLAY": f":{_free_display()}"}
    proc = subprocess.run(
        [sys.executable, "-m", "snakectl.cli", "view", str(MUJOCO)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert "no usable display" in proc.stderr and "recording.rrd" in proc.stderr


def _free_display() -> int:
    for n in range(90, 200):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            return n
    raise RuntimeError("no free X display number")


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb is not installed (.ci/run installs it)")
def test_view_opens_under_xvfb_and_runs_the_loop():
    """Under a virtual X server the passive viewer opens, the loop runs to its end at 8x real
    time, and the window closes cleanly (exit 0)."""
    n = _free_display()
    xvfb = subprocess.Popen(
        ["Xvfb", f":{n}", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        for _ in range(50):
            if os.path.exists(f"/tmp/.X11-unix/X{n}"):
                break
            time.sleep(0.1)
        env = {**_no_display_env(), "DISPLAY": f":{n}"}
        t0 = time.monotonic()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "snakectl.cli",
                "view",
                str(MUJOCO),
                "--set",
                "duration=2",
                "--speed",
                "8",
            ],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert "paper_section5_mujoco: completed" in proc.stdout
        assert time.monotonic() - t0 > 0.25  # paced: 2 s at 8x takes at least 0.25 s
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)


def test_the_headless_viewer_shows_a_kinematic_and_a_mujoco_recording(tmp_path, liftoff_run):
    """The real viewer opens both recordings: no ERROR in its log, no view reporting what it
    failed to draw, and a 3-D view that is not blank (the snake's and the paths' colours)."""
    from snakectl.io.viewer import HeadlessViewer, ViewerUnavailable, snapshot

    kin = tmp_path / "kin"
    run_scenario(load_scenario(KINEMATIC, {"duration": 10.0, "outputs.figures": False}), kin)
    try:
        viewer = HeadlessViewer(state_dir=tmp_path / "viewer").__enter__()
    except ViewerUnavailable as exc:
        pytest.fail(f"{exc}\n(install mesa-vulkan-drivers libvulkan1, as .ci/run does)")
    try:
        for run, t in ((kin, 8.0), (liftoff_run, 5.5)):
            shot = snapshot(viewer, run / "recording.rrd", tmp_path / f"shots_{run.name}", time_s=t)
            assert not shot.errors, shot.errors
            assert not shot.reports, shot.reports
            assert len(shot.views) >= 10
            assert _coloured_share(shot.views["snake"]) > 0.002, run
    finally:
        viewer.__exit__(None, None, None)
    assert "127.0.0.1" in viewer.url


def _coloured_share(png: Path) -> float:
    """Share of a screenshot's pixels that are saturated colours (the view's grid and background
    are grey)."""
    import matplotlib.image as mpimg

    img = mpimg.imread(png)[..., :3]
    sat = img.max(axis=2) - img.min(axis=2)
    return float(np.mean(sat > 0.25))


def test_the_viewer_binds_the_loopback_interface_only(tmp_path):
    from snakectl.io.viewer import HeadlessViewer

    with HeadlessViewer(state_dir=tmp_path / "viewer") as viewer:
        with socket.socket() as s:  # the port is taken on 127.0.0.1 ...
            with pytest.raises(OSError):
                s.bind(("127.0.0.1", viewer.port))
        log = viewer.process_log()
    assert "0.0.0.0" not in log
