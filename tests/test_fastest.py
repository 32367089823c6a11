"""snakectl fastest: the per-row schedule search, its criteria and its refusals."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hostile_cli import assert_exit, cli, shown

from snakectl.io.loading import load_scenario
from snakectl.study.fastest import Criteria, split_heads

from hostile import mujoco_base, write


def _short_mujoco(tmp_path: Path) -> Path:
    """A 1 s MuJoCo scenario: at rest, then a step of v_r to 0.6 m/s at t = 0.5 s."""
    data = mujoco_base()
    data["duration"] = 1.0
    data["reference"]["table"] = [
        {"t0": 0.0, "t1": 0.5, "v": [0.0, 0.0, 0.0]},
        {"t0": 0.5, "t1": 1.0, "v": [0.6, 0.0, 0.0]},
    ]
    return write(tmp_path, data)


def _summary(completed=True, lat=0.1, lift=0.0, use=0.5):
    slip = {"worst_wheel_lateral_rms_pct": lat, "liftoff_fraction_max": lift, "friction_use_max": use}
    return {
        "completed": completed,
        "stop_reason": None if completed else "tipped_over",
        "metrics": {"slip": slip},
    }


def test_criteria_refuse_each_way_a_run_stops_being_physically_real():
    c = Criteria(slip_pct=0.5, friction_budget=0.9)
    assert c.verdict(_summary()) is None
    assert "did not complete" in c.verdict(_summary(completed=False))
    assert "lateral slip" in c.verdict(_summary(lat=0.5))
    assert "lifted off" in c.verdict(_summary(lift=1e-6))
    assert "friction use" in c.verdict(_summary(use=0.95))
    assert Criteria(0.5).verdict(_summary(use=0.95)) is None  # no budget: friction use is free
    assert "no slip metrics" in c.verdict({"completed": True, "metrics": {}})


def test_split_heads_keeps_v_r_of_every_instant():
    table = [
        {"t0": 0.0, "t1": 5.0, "v": [0.0, 0.0, 0.0]},
        {"t0": 5.0, "t1": 13.0, "v": [0.6, 0.0, 0.0], "dv_dt": [0.0, 0.0, 0.05]},
        {"t0": 13.0, "t1": 13.5, "v": [0.6, 0.0, 0.4]},
    ]
    out = split_heads(table, 1.0)
    assert [(r["t0"], r["t1"]) for r in out] == [(0.0, 5.0), (5.0, 6.0), (6.0, 13.0), (13.0, 13.5)]
    assert out[2]["v"] == pytest.approx([0.6, 0.0, 0.05])  # v + dv_dt x head
    assert out[1]["dv_dt"] == out[2]["dv_dt"] == [0.0, 0.0, 0.05]
    assert split_heads(table, 0.0) == [dict(r, dv_dt=r.get("dv_dt", [0.0, 0.0, 0.0])) for r in table]


@pytest.mark.full
def test_fastest_writes_a_schedule_that_holds_its_own_bounds(tmp_path: Path):
    """A short MuJoCo scenario whose second row starts with a step of v_r: the search picks a
    slow-down per row from the ladder, writes a scenario with them, and that scenario, run by
    `snakectl check`, meets the bounds it declares."""
    path = _short_mujoco(tmp_path)
    r = cli(tmp_path, "fastest", str(path), "--ladder", "1,4,16", "--out", "fast.yaml")
    assert_exit(r, 0)
    fast = tmp_path / "fast.yaml"
    text = fast.read_text()
    assert "&id" not in text and "*id" not in text  # repeated values written out, no YAML anchors
    assert "# Written by snakectl fastest from" in text and "snakectl fastest " in text  # the command
    assert "wrote fast.yaml" in r.stdout, shown(r)
    spec = yaml.safe_load(text)
    assert spec["name"] == "hostile_base_fast"
    assert len(spec["time_scale"]) == 2 and set(spec["time_scale"]) <= {1.0, 4.0, 16.0}, spec["time_scale"]
    assert "total" in r.stdout and "share" in r.stdout, shown(r)
    scen = load_scenario(fast)
    assert scen.duration == pytest.approx(0.5 * sum(spec["time_scale"]))
    check = cli(tmp_path, "check", "fast.yaml", "--out", "checked")
    assert_exit(check, 0)


#: Each refused use of fastest (the scenario's path is SCENARIO) and what its error says.
REFUSALS = [
    (["--plant", "kinematic"], ["slip log"]),
    (["--ladder", "0.5,2"], ["--ladder"]),
    (["--friction-budget", "0"], ["error in --friction-budget"]),
    (["--head", "-1"], ["error in --head"]),
    (["--head", "0.1", "--set", "reference.blend_s=0.2"], ["blend_s", "--head"]),
    (["--out", "SCENARIO"], ["would replace it"]),
    (
        ["--set", "governor.enabled=true", "--set", "time_scale=8"],
        ["key 'governor'", "sets the slow-down itself"],
    ),
]


def test_fastest_refuses_a_plant_without_slip_and_a_bad_ladder(tmp_path: Path):
    path = write(tmp_path, mujoco_base())
    for extra, says in REFUSALS:
        r = cli(tmp_path, "fastest", str(path), *[str(path) if a == "SCENARIO" else a for a in extra])
        assert_exit(r, 2)
        assert all(s in r.stderr for s in says), shown(r)
    assert not (tmp_path / "runs").exists()


def test_each_row_s_trial_runs_through_the_blend_into_the_next_row(monkeypatch):
    """With reference.blend_s, the window around a row's end belongs to both rows: the trial that
    decides a row runs to the end of that window (its exit is paid there), capped at the run's end."""
    import snakectl.io.run as run_module
    from snakectl.study.fastest import search_fastest

    ends = []

    class _Outcome:
        summary = {"completed": True, "metrics": {"slip": {"worst_wheel_lateral_rms_pct": 0.0}}}

    def fake_run(scen, out, artifacts="all"):
        ends.append(scen.spec.duration)
        return _Outcome()

    monkeypatch.setattr(run_module, "run_scenario", fake_run)
    paper = Path(__file__).resolve().parents[1] / "snakectl" / "scenarios" / "paper_section5_mujoco_slow.yaml"
    sched = search_fastest(paper, {"reference.blend_s": 1.0}, ladder=(1.0,))
    assert sched.feasible and sched.factors == [1.0] * 9
    assert ends == [5.5, 13.5, 21.5, 28.5, 37.5, 45.5, 51.5, 55.5, 60.0]


@pytest.mark.full
def test_ctrl_c_during_the_search_writes_nothing_and_says_so(tmp_path: Path):
    from hostile_cli import run_and_signal

    path = _short_mujoco(tmp_path)
    r = run_and_signal(tmp_path, ["fastest", str(path), "--out", "fast.yaml"], [("row 0 at s = 8: ok", 2)])
    out = f"exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    assert r.sent == ["row 0 at s = 8: ok"], out
    assert r.returncode == 130, out
    assert "Traceback" not in r.stdout + r.stderr, out
    assert "SIGINT during the search" in r.stderr and "nothing written" in r.stderr, out
    assert not (tmp_path / "fast.yaml").exists()


def test_fastest_refuses_heads_too_short_for_the_ramps_before_any_run(tmp_path: Path):
    """A head of 1 s cannot hold a 1 s blend and two 1 s ramps of the clock: refused before the
    search starts, not after the runs that reach that row."""
    slow = Path(__file__).resolve().parents[1] / "snakectl" / "scenarios" / "paper_section5_mujoco_slow.yaml"
    sets = ["--set", "reference.blend_s=1", "--set", "time_scale_ramp_s=1"]
    r = cli(tmp_path, "fastest", str(slow), "--head", "1", *sets, "--progress", "none")
    assert_exit(r, 2)
    assert "key 'time_scale_ramp_s'" in r.stderr and "after --head" in r.stderr, shown(r)
    assert "row 0 at" not in r.stderr  # no run was made


def test_the_schedules_run_time_counts_the_last_row_up_to_the_duration():
    """A scenario shortened by ``duration`` runs its last row only to there: the table of where
    the time goes (and the written duration bound) says so, ramps of the clock included."""
    from snakectl.study.fastest import Schedule

    table = [{"t0": 0.0, "t1": 5.0}, {"t0": 5.0, "t1": 13.0}, {"t0": 13.0, "t1": 21.0}]
    full = Schedule(table, [4.0, 4.0, 8.0], True, None)
    assert full.run_time_s == 5 * 4 + 8 * 4 + 8 * 8
    short = Schedule(table, [4.0, 4.0, 8.0], True, None, ramp_s=1.0, blend_s=1.0, duration=8.0)
    assert short.run_time_s == pytest.approx(20.0 + 3 * 4.0)
    assert [r["run_time_s"] for r in short.rows_report()] == pytest.approx([20.0, 12.0, 0.0])
