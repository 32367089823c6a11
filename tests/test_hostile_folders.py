"""Run folders: a rerun removes the files of the earlier run and only those, a folder snakectl
did not write is refused untouched, every run has its own recording id, and a full or
read-only disk is told as such with no partial result left behind.

The full disk is a real one: a 64 kB tmpfs mounted for the test (root only; skipped with the
reason otherwise), so that the OS itself raises ENOSPC in whatever file the run is writing.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import rerun.chunk as rrc
from hostile_cli import (
    TIMEOUT_S,
    assert_bad_input,
    assert_consistent,
    assert_exit,
    cli,
    listing,
    scenario,
    summary,
    tree,
)

from conftest import RERUN_ENV

BASE_FILES = {"summary.json", "timeseries.npz", "recording.rrd"}
FIGURES = {"fig2_z_norm.png", "fig3_paths.png", "fig4_shape.png"}


@pytest.mark.full  # two runs that draw their figures: about 2 s
def test_rerun_removes_the_earlier_runs_files_and_keeps_the_users(tmp_path: Path):
    """A run with figures, then one without into the same folder: the old figures go, the
    user's note stays."""
    with_figs = scenario(tmp_path, name="again", figures=True, file="figs.yaml")
    assert_exit(cli(tmp_path, "run", str(with_figs), "--out", "out"), 0)
    out = tmp_path / "out"
    assert listing(out) == BASE_FILES | FIGURES
    (out / "notes.txt").write_text("my notes\n")
    first_id = summary(out)["recording_id"]
    plain = scenario(tmp_path, name="again", file="plain.yaml")
    assert_exit(cli(tmp_path, "run", str(plain), "--out", "out"), 0)
    assert listing(out) == BASE_FILES | {"notes.txt"}
    assert (out / "notes.txt").read_text() == "my notes\n"
    s = assert_consistent(out, foreign={"notes.txt"})
    assert s["recording_id"] != first_id and s["scenario_file"].endswith("plain.yaml")


def test_files_the_earlier_summary_lists_are_removed_and_no_others(tmp_path: Path):
    path = scenario(tmp_path, name="listed")
    assert_exit(cli(tmp_path, "run", str(path), "--out", "out"), 0)
    out = tmp_path / "out"
    s = summary(out)
    s["files"].append("plugin_table.csv")  # as a snakectl that writes one more file would
    (out / "summary.json").write_text(json.dumps(s))
    (out / "plugin_table.csv").write_text("1,2\n")
    (out / "unlisted.csv").write_text("3,4\n")
    assert_exit(cli(tmp_path, "run", str(path), "--out", "out"), 0)
    assert listing(out) == BASE_FILES | {"unlisted.csv"}
    assert (out / "unlisted.csv").read_text() == "3,4\n"


def test_leftovers_of_a_crashed_run_are_replaced(tmp_path: Path):
    """Temporary files and a broken recording, no summary (a run killed while writing): the
    folder is snakectl's, so it is emptied of them and reused."""
    out = tmp_path / "out"
    out.mkdir()
    for name in ("summary.json.tmp", "timeseries.npz.tmp", "recording.rrd"):
        (out / name).write_bytes(b"half written")
    path = scenario(tmp_path, name="crashed")
    assert_exit(cli(tmp_path, "run", str(path), "--out", "out"), 0)
    assert listing(out) == BASE_FILES
    s = assert_consistent(out)  # the recording verifies: it is the new one
    assert s["completed"] is True


@pytest.mark.parametrize(
    ("contents", "named"),
    [
        ({"data.csv": "1,2\n"}, "data.csv"),
        # a summary.json that is not a snakectl summary makes the folder the user's, whole
        ({"summary.json": '{"hello": 1}\n', "recording.rrd": "mine"}, "summary.json"),
    ],
    ids=["foreign_file", "foreign_summary"],
)
def test_a_folder_snakectl_did_not_write_is_refused_untouched(contents: dict, named: str, tmp_path: Path):
    out = tmp_path / "out"
    out.mkdir()
    for name, text in contents.items():
        (out / name).write_text(text)
    path = scenario(tmp_path, name="refused")
    before = {p: p.read_bytes() for p in out.iterdir()}
    proc = cli(tmp_path, "run", str(path), "--out", "out")
    assert_bad_input(proc, "out", named, "not a snakectl run folder")
    assert {p: p.read_bytes() for p in out.iterdir()} == before


def test_out_as_the_current_folder_is_refused(tmp_path: Path):
    path = scenario(tmp_path, name="here")
    before = tree(tmp_path)
    proc = cli(tmp_path, "run", str(path), "--out", ".")
    assert_bad_input(proc, "here.yaml", "not a snakectl run folder")
    assert tree(tmp_path) == before


def _rrd_recording_id(rrd: Path) -> str:
    (entry,) = rrc.RrdReader(str(rrd)).recordings()
    return entry.recording_id


def test_every_run_has_its_own_recording_id(tmp_path: Path):
    """Two runs of one scenario, and one with another seed: three ids; the two runs of the
    same settings share the settings digest, the other seed does not."""
    path = scenario(tmp_path, name="ident")
    other = scenario(tmp_path, name="ident", seed=7, file="seed7.yaml")
    for args in (("a", path), ("b", path), ("c", other)):
        assert_exit(cli(tmp_path, "run", str(args[1]), "--out", args[0]), 0)
    ids = {k: summary(tmp_path / k)["recording_id"] for k in "abc"}
    assert len(set(ids.values())) == 3, ids
    pattern = re.compile(r"^ident-([0-9a-f]{12})-\d{8}T\d{6}Z-[0-9a-f]{8}$")
    digests = {k: pattern.match(v).group(1) for k, v in ids.items()}
    assert digests["a"] == digests["b"] != digests["c"], ids
    for k in "abc":
        assert _rrd_recording_id(tmp_path / k / "recording.rrd") == ids[k]


def _mount_tmpfs(point: Path, options: str) -> None:
    if os.geteuid() != 0:
        pytest.skip("mounting a tiny tmpfs needs root; the full-disk cases run as root (CI)")
    point.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)], capture_output=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({res.stderr.decode(errors='replace').strip()})")


@pytest.fixture
def small_disk(tmp_path: Path):
    """A 1 MB file system: room for a 0.5 s run as estimated before it starts."""
    point = tmp_path / "small"
    _mount_tmpfs(point, "size=1m")
    yield point
    subprocess.run(["umount", str(point)], check=True)


def _fill(disk: Path) -> None:
    """Write zeros into ``disk`` until it is full."""
    with open(disk / "filler", "wb", buffering=0) as f:  # unbuffered: closing writes nothing more
        try:
            while True:
                f.write(b"\0" * 4096)
        except OSError:
            pass


@pytest.mark.full  # a process of its own, paused with SIGSTOP while its disk fills: seconds
@pytest.mark.parametrize(("figures", "phase"), [(False, "recording"), (True, "figures")])
def test_a_full_disk_is_told_and_leaves_no_partial_result(figures: bool, phase: str, small_disk, tmp_path):
    """The run fits when it starts; when it announces ``phase``, it is paused, the disk is filled
    and it goes on: the write of that phase fails for want of space, deterministically."""
    path = scenario(tmp_path, name="full", figures=figures)
    out = small_disk / "run"
    cmd = [sys.executable, "-m", "snakectl.cli", "run", str(path), "--out", str(out), "--progress", "lines"]
    proc = subprocess.Popen(
        cmd, cwd=tmp_path, env=RERUN_ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    err = []
    for line in proc.stderr:
        err.append(line)
        if line.strip() == f"full: phase {phase}":
            os.kill(proc.pid, signal.SIGSTOP)
            _fill(small_disk)
            os.kill(proc.pid, signal.SIGCONT)
            break
    stdout, rest = proc.communicate(timeout=TIMEOUT_S)
    stderr = "".join(err) + rest
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stdout + stderr, stderr
    assert "the disk is full" in stderr, stderr
    assert str(out) in stderr, stderr
    assert f"phase {phase}" in stderr, stderr
    assert "Fix:" in stderr
    assert out.is_dir() and listing(out) == set(), listing(out)


def test_a_read_only_disk_is_bad_input(tmp_path: Path):
    point = tmp_path / "ro"
    _mount_tmpfs(point, "size=64k,ro")
    try:
        path = scenario(tmp_path, name="ro")
        out = point / "run"
        proc = cli(tmp_path, "run", str(path), "--out", str(out))
        assert_bad_input(proc, str(out), "Read-only file system")
        assert listing(point) == set()
    finally:
        subprocess.run(["umount", str(point)], check=True)
