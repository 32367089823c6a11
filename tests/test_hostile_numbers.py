"""Numbers near the float limits: each magnitude is refused by ``validate`` with the bound its
field documents (positions beyond 1e6 m, reference speeds beyond 100, slopes beyond 1000,
gains, durations, rates, MuJoCo's physical settings), not left to overflow inside a run.
Positive controls just inside the bounds run to an honest end."""

from __future__ import annotations

from pathlib import Path

import pytest

from hostile import assert_honest_end, assert_refused, base, cli, mujoco_base, set_key, write


def _row(k: int, key: str, value) -> dict:
    data = base()
    data["reference"]["table"][k][key] = value
    return data


def _overflowing_steps() -> dict:
    # each within its range; their product 1e11 control steps is refused
    data = set_key(base(), "control_rate_hz", 1e5)
    data["duration"] = 1e6
    data["reference"]["table"][-1]["t1"] = 1e6
    return data


def _generator(speed: float) -> dict:
    data = base()
    data["reference"] = {"generator": {"type": "straight_line", "speed": speed}}
    return data


CASES = [
    # (id, scenario, key the message names, the bound it quotes)
    ("initial_x_1e308", set_key(base(), "initial.g", [1e308, 0.0, 0.0]), "initial.g[0]", "1000000"),
    ("initial_theta_beyond_1e6", set_key(base(), "initial.g", [0.0, 0.0, 2e6]), "initial.g[2]", "1000000"),
    (
        "reference_g0_y_minus_1e300",
        set_key(base(), "reference.g0", [0.0, -1e300, 0.0]),
        "reference.g0[1]",
        "1000000",
    ),
    ("reference_slope_1e308", _row(1, "dv_dt", [0.0, 0.0, 1e308]), "reference.table[1].dv_dt[2]", "1000"),
    ("reference_speed_1e3", _row(0, "v", [1e3, 0.0, 0.0]), "reference.table[0].v[0]", "100"),
    ("row_end_1e308", _row(1, "t1", 1e308), "reference.table[1].t1", "10000000"),
    ("reference_beta_1e308", set_key(base(), "reference.beta", 1e308), "reference.beta", "10000"),
    ("duration_1e308", set_key(base(), "duration", 1e308), "duration", "1000000"),
    ("duration_times_rate", _overflowing_steps(), "control_rate_hz", "5e7"),
    ("gain_k_g_1e300", set_key(base(), "controller.k_g", 1e300), "controller.k_g", "10000"),
    ("tf_eps_1e300", set_key(base(), "controller.tf.eps", 1e300), "controller.tf.eps", "100"),
    ("generator_speed_1e308", _generator(1e308), "reference.generator.speed", "100"),
    (
        "record_rate_1e308",
        set_key(base(), "outputs.record_rate_hz", 1e308),
        "outputs.record_rate_hz",
        "100000",
    ),
    ("mujoco_friction_1e20", set_key(mujoco_base(), "plant.friction", 1e20), "plant.friction", "100"),
    (
        "mujoco_segment_mass_1e300",
        set_key(mujoco_base(), "plant.segment_mass", 1e300),
        "plant.segment_mass",
        "10000",
    ),
    ("mujoco_settle_1e9_s", set_key(mujoco_base(), "plant.settle_s", 1e9), "plant.settle_s", "100"),
]


@pytest.mark.parametrize(("data", "key", "bound"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_validate_refuses_magnitude(data: dict, key: str, bound: str, tmp_path: Path):
    scen = write(tmp_path, data)
    proc = cli(tmp_path, "validate", str(scen))
    assert_refused(proc, None, str(scen), f"key '{key}'", bound)


def test_run_refuses_before_writing(tmp_path: Path):
    scen = write(tmp_path, CASES[0][1])
    out = tmp_path / "out"
    assert_refused(cli(tmp_path, "run", str(scen), "--out", str(out)), out, str(scen), "initial.g[0]")


def test_far_from_the_origin_runs(tmp_path: Path):
    """Positive control: start and reference just inside +-1e6 m run to an honest end with the
    same error as at the origin (the controller works on g_r^-1 g)."""
    far = [999_999.0, -999_999.0, 0.0]
    out = tmp_path / "out"
    data = set_key(set_key(base(), "initial.g", far), "reference.g0", far)
    summary = assert_honest_end(cli(tmp_path, "run", str(write(tmp_path, data)), "--out", str(out)), out)
    assert summary["completed"] is True
    ref_out = tmp_path / "ref"
    ref = assert_honest_end(
        cli(tmp_path, "run", str(write(tmp_path, base(), "origin.yaml")), "--out", str(ref_out)), ref_out
    )
    assert summary["metrics"]["z_norm_max"] == pytest.approx(ref["metrics"]["z_norm_max"], rel=1e-6)


def test_fastest_reference_ends_honestly(tmp_path: Path):
    """Positive control: the fastest reference allowed (100 m/s) is accepted and ends honestly:
    completed, or stopped with a reason (the shape cannot follow it)."""
    out = tmp_path / "out"
    data = _row(1, "v", [100.0, 0.0, 0.0])
    assert_honest_end(cli(tmp_path, "run", str(write(tmp_path, data)), "--out", str(out)), out)
