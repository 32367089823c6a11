"""Studies run end to end: on the local pool and on a Dask cluster bound to 127.0.0.1 (same table,
value for value), resumed, with a failing point, a point past its time limit, a worker killed
mid-point, and Ctrl-C; malformed invocations are refused with exit 2."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from hostile_cli import assert_bad_input, assert_exit, cli, shown

from snakectl.study.points import load_study
from snakectl.study.pool import LocalPool
from snakectl.study.sweep import sweep

from conftest import RERUN_ENV, ROOT

pytestmark = pytest.mark.full

PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
#: Columns that measure the machine (wall time, start time, ids), not the point.
MACHINE = ("wall_s", "timing.", "started_utc", "recording_id", "command", "scenario_file")


def write_study(
    folder: Path, body: str, name: str = "study.yaml", fixed: str = "{duration: 3.0, outputs.figures: false}"
) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / name
    p.write_text(f"name: t\nbase: {PAPER}\nset: {fixed}\n" + body)
    return p


GRID = """
grid:
  controller.k_g: [1.0, 2.0]
zip:
  - {controller.tf.eps: [0.5, 1.0], controller.k_eta: [3.0, 6.0]}
outputs:
  figures:
    - {name: z, kind: line, x: controller.k_g, y: metrics.z_norm_max}
    - {name: zw, kind: ecdf, metrics: ["metrics.windows[*].z_norm_max"]}
"""


def comparable(rows):
    return [{k: v for k, v in r.items() if not any(k.startswith(m) for m in MACHINE)} for r in rows]


def table(folder: Path) -> list[dict]:
    return pq.read_table(folder / "results.parquet").to_pylist()


def test_the_pool_and_a_dask_cluster_give_the_same_table(tmp_path):
    from distributed import LocalCluster

    from snakectl.study.cluster import DaskExecutor

    study = load_study(write_study(tmp_path, GRID))
    pool = sweep(study, tmp_path / "pool", LocalPool(2, tmp_path / "pool" / "workers"))
    assert pool.status == "completed" and len(pool.rows) == 4 and all(r["completed"] for r in pool.rows)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        for w in cluster.workers.values():
            assert w.address.startswith("tcp://127.0.0.1:")
        dask = sweep(study, tmp_path / "dask", DaskExecutor(cluster.scheduler_address, None))
    assert dask.status == "completed"
    a, b = comparable(table(tmp_path / "pool")), comparable(table(tmp_path / "dask"))
    assert [r["point"] for r in a] == ["p0000", "p0001", "p0002", "p0003"]
    assert a == b  # every swept value and every number of every summary
    assert a[0]["metrics.z_norm_max"] > 0 and "metrics.windows[0].z_norm_max" in a[0]
    # the CSV holds the same rows; study.json the resolved points and where the figures are
    csv = (tmp_path / "pool" / "results.csv").read_text().splitlines()
    assert len(csv) == 5 and csv[0].startswith('"point"')
    info = json.loads((tmp_path / "dask" / "study.json").read_text())
    assert info["status"] == "completed" and info["executor"]["kind"] == "dask" and len(info["points"]) == 4
    assert info["figures"] == ["figures/z.png", "figures/zw.png"]
    assert all((tmp_path / "dask" / f).stat().st_size > 10_000 for f in info["figures"])
    assert info["points"][3]["values"] == {
        "controller.k_g": 2.0,
        "controller.tf.eps": 1.0,
        "controller.k_eta": 6.0,
    }


def test_resume_keeps_what_completed_with_the_same_scenario_and_runs_the_rest(tmp_path):
    s = write_study(tmp_path, GRID)
    out = tmp_path / "out"
    first = cli(tmp_path, "sweep", str(s), "--out", str(out), "--workers", "2")
    assert_exit(first, 0)
    before = {r["point"]: r for r in table(out)}
    (out / "points" / "p0002" / "summary.json").unlink()  # as if killed before its summary
    again = cli(tmp_path, "sweep", str(s), "--out", str(out))
    assert_bad_input(again, str(out), "--resume")  # never overwritten unasked
    resumed = cli(tmp_path, "sweep", str(s), "--out", str(out), "--resume", "--progress", "lines")
    assert_exit(resumed, 0)
    rows = {r["point"]: r for r in table(out)}
    assert [rows[p]["resumed"] for p in sorted(rows)] == [True, True, False, True]
    assert "3 kept from before" in resumed.stderr
    for p in rows:  # the numbers are the same, rerun or kept
        assert comparable([rows[p]])[0] | {"resumed": None} == comparable([before[p]])[0] | {"resumed": None}
    # another resolved scenario (a longer duration) keeps nothing
    s.write_text(s.read_text().replace("duration: 3.0", "duration: 4.0"))
    third = cli(tmp_path, "sweep", str(s), "--out", str(out), "--resume")
    assert_exit(third, 0)
    assert not any(r["resumed"] for r in table(out)) and all(r["duration_s"] == 4.0 for r in table(out))


def test_a_failing_point_and_a_point_past_its_time_limit_become_rows_and_the_others_go_on(tmp_path):
    # at 10 Hz, k_g = k_eta = 30 makes the discrete loop unstable: the run stops on a singular shape;
    # at 20 kHz the point takes seconds, past timeout_s = 1.5
    s = write_study(
        tmp_path,
        fixed="{outputs.figures: false}",
        body="""
zip:
  - controller.k_g: [1.0, 30.0, 1.0]
    controller.k_eta: [3.0, 30.0, 3.0]
    control_rate_hz: [10.0, 10.0, 20000.0]
    outputs.record_rate_hz: [10.0, 10.0, 10.0]
    duration: [3.0, 3.0, 60.0]
timeout_s: 1.5
outputs: {recordings: failed}
""",
    )
    out = tmp_path / "out"
    proc = cli(tmp_path, "sweep", str(s), "--out", str(out), "--workers", "1")
    assert_exit(proc, 1)  # some point did not complete
    rows = table(out)
    ok, unstable, slow = rows
    assert ok["completed"] and ok["stop_reason"] is None
    assert not unstable["completed"] and unstable["stop_reason"] == "near_singular_shape"
    assert not slow["completed"] and slow["stop_reason"] == "timeout", slow
    assert "timeout_s = 1.5 s" in slow["stop_message"] and slow["wall_s"] < 1.5 + 15
    # the stopped run wrote its summary (SIGTERM: what it recorded is kept), and its recording
    s_slow = json.loads((out / "points" / "p0002" / "summary.json").read_text())
    assert s_slow["stop_reason"] == "terminated" and 0 < s_slow["duration_s"] < 60
    assert (out / "points" / "p0002" / "recording.rrd").is_file()
    assert (out / "points" / "p0001" / "recording.rrd").is_file()  # failed: recorded
    assert not (out / "points" / "p0000" / "recording.rrd").exists()  # completed: not recorded
    assert "2 not (near_singular_shape, timeout)" in proc.stdout


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(x) for x in out]


def _sweep_process(tmp_path, s, out, *extra):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "snakectl.cli",
            "sweep",
            str(s),
            "--out",
            str(out),
            "--progress",
            "lines",
            *extra,
        ],
        cwd=tmp_path,
        env=RERUN_ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(path: Path, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.05)


LONG = "grid:\n  controller.k_g: [1.0, 1.5, 2.0]\n"
LONG_SET = "{duration: 60.0, control_rate_hz: 10000.0, outputs.figures: false}"


def test_a_worker_killed_mid_point_is_a_row_and_the_study_goes_on(tmp_path):
    s = write_study(tmp_path, LONG, fixed=LONG_SET)
    out = tmp_path / "out"
    proc = _sweep_process(tmp_path, s, out, "--workers", "1")
    try:
        _wait_for(out / "points" / "p0000")  # its run has begun
        time.sleep(0.5)
        workers = _children(proc.pid)
        assert len(workers) == 1, workers
        os.kill(workers[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 1, stdout + stderr
    assert "Traceback" not in stderr
    rows = table(out)
    assert [r["completed"] for r in rows] == [False, True, True]
    assert rows[0]["stop_reason"] == "worker_died" and "SIGKILL" in rows[0]["error"]


def test_ctrl_c_leaves_a_valid_partial_table_and_resume_finishes_it(tmp_path):
    s = write_study(tmp_path, LONG, fixed=LONG_SET)
    out = tmp_path / "out"
    proc = _sweep_process(tmp_path, s, out, "--workers", "1")
    try:
        _wait_for(out / "points" / "p0001")  # p0000 done, p0001 running
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 130, stdout + stderr
    assert "Traceback" not in stdout + stderr and "--resume continues it" in stderr
    rows = table(out)
    assert [r["point"] for r in rows] == ["p0000", "p0001"]
    assert rows[0]["completed"] and not rows[1]["completed"] and rows[1]["stop_reason"] == "interrupted"
    info = json.loads((out / "study.json").read_text())
    assert info["status"] == "interrupted" and info["counts"]["rows"] == 2
    s_1 = json.loads((out / "points" / "p0001" / "summary.json").read_text())
    assert s_1["stop_reason"] == "interrupted" and s_1["stop_phase"] == "loop"
    done = cli(tmp_path, "sweep", str(s), "--out", str(out), "--resume")
    assert_exit(done, 0)
    assert [r["resumed"] for r in table(out)] == [True, False, False]


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--workers", "0"], ["--workers"]),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["--workers"]),
        (["--security", "x.yaml"], ["--security", "--scheduler"]),
        (["--scheduler", "http://127.0.0.1:8786"], ["--scheduler", "tcp://HOST:PORT"]),
        (["--scheduler", "tcp://127.0.0.1:9"], ["--scheduler", "no Dask scheduler answered"]),
        (["--out", ""], ["--out"]),
    ],
)
def test_bad_invocations_are_refused(tmp_path, args, names):
    s = write_study(tmp_path, GRID)
    proc = cli(tmp_path, "sweep", str(s), *args)
    assert_bad_input(proc, *names)
    assert not (tmp_path / "runs").exists()


def test_a_malformed_study_file_exits_2_and_runs_nothing(tmp_path):
    s = write_study(tmp_path, "grid: {controller.k_g: [1.0, 1e9]}\n")
    proc = cli(tmp_path, "sweep", str(s), "--out", str(tmp_path / "out"))
    assert_bad_input(proc, str(PAPER), "controller.k_g", "point p0001", "study")
    assert not (tmp_path / "out").exists()
    (tmp_path / "bad.yaml").write_text("name: t\nbase: [\n")
    assert_bad_input(cli(tmp_path, "sweep", "bad.yaml"), "bad.yaml", "does not parse")
    assert_bad_input(cli(tmp_path, "sweep", "missing.yaml"), "missing.yaml", "does not exist")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "mine.txt").write_text("x")
    ok = write_study(tmp_path, GRID, "ok.yaml")
    assert_bad_input(cli(tmp_path, "sweep", str(ok), "--out", "foreign"), "foreign", "no study.json")
    assert (tmp_path / "foreign" / "mine.txt").read_text() == "x"


def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def test_a_tls_scheduler_needs_the_study_s_certificates(tmp_path):
    from distributed import LocalCluster
    from distributed.security import Security

    pki = tmp_path / "pki"
    pki.mkdir()
    # a self-signed CA and one certificate it signs, for 127.0.0.1
    _openssl(
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-days",
        "2",
        "-subj",
        "/CN=snakectl-test-ca",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
        cwd=pki,
    )
    (pki / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1\n")
    _openssl(
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-subj",
        "/CN=127.0.0.1",
        "-keyout",
        "node.key",
        "-out",
        "node.csr",
        cwd=pki,
    )
    _openssl(
        "x509",
        "-req",
        "-in",
        "node.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-days",
        "2",
        "-extfile",
        "ext.cnf",
        "-out",
        "node.pem",
        cwd=pki,
    )
    sec = Security(
        tls_ca_file=str(pki / "ca.pem"),
        tls_client_cert=str(pki / "node.pem"),
        tls_client_key=str(pki / "node.key"),
        tls_scheduler_cert=str(pki / "node.pem"),
        tls_scheduler_key=str(pki / "node.key"),
        tls_worker_cert=str(pki / "node.pem"),
        tls_worker_key=str(pki / "node.key"),
        require_encryption=True,
    )
    (tmp_path / "tls.yaml").write_text(
        "tls_ca_file: pki/ca.pem\ntls_client_cert: pki/node.pem\ntls_client_key: pki/node.key\n"
        "require_encryption: true\n"
    )
    s = write_study(tmp_path, "grid: {controller.k_g: [1.0, 2.0]}\n")
    with LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=True,
        host="127.0.0.1",
        protocol="tls",
        security=sec,
        dashboard_address=None,
    ) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tls://127.0.0.1:")
        plain = cli(tmp_path, "sweep", str(s), "--out", "a", "--scheduler", addr.replace("tls://", "tcp://"))
        assert_bad_input(plain, "--scheduler", "no Dask scheduler answered")
        ok = cli(tmp_path, "sweep", str(s), "--out", "b", "--scheduler", addr, "--security", "tls.yaml")
        assert_exit(ok, 0)
    rows = table(tmp_path / "b")
    assert [r["completed"] for r in rows] == [True, True]
    assert not math.isnan(rows[1]["metrics.z_norm_max"]), shown(ok)


def test_a_worker_signalled_between_points_runs_the_next_one(tmp_path):
    """A time limit that fires as its point ends, or a Ctrl-C between points, must neither end
    the worker nor stop the next point."""
    from snakectl.study.worker import PointWorker

    w = PointWorker(tmp_path / "w.log")
    try:
        task = {
            "base": str(PAPER),
            "overrides": {"duration": 1.0, "outputs.figures": False},
            "artifacts": "none",
        }
        first = w.call({**task, "out": str(tmp_path / "a")})
        assert first["summary"]["completed"]
        w.signal(signal.SIGTERM)
        time.sleep(0.5)
        assert w.alive()
        second = w.call({**task, "out": str(tmp_path / "b")})
        assert second["summary"]["completed"] and not second["timed_out"], second
    finally:
        w.close()
