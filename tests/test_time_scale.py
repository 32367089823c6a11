"""Time scaling: a slowed-down scenario traces the same path on the kinematic plant."""

from pathlib import Path

import numpy as np
import pytest

from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_section5.yaml"


def test_scaled_scenario_has_scaled_reference_and_gains():
    a = load_scenario(PAPER, {"time_scale": 1.0})
    b = load_scenario(PAPER, {"time_scale": 4.0})
    assert b.duration == 4 * a.duration
    assert b.controller_spec().k_g == a.controller_spec().k_g / 4
    assert b.controller_spec().k_eta == a.controller_spec().k_eta / 4
    ra, rb = a.reference(), b.reference()
    assert rb.beta == ra.beta / 16
    t = np.linspace(0.0, a.duration, 601)
    sa, sb = ra.sample(t), rb.sample(4 * t)
    np.testing.assert_allclose(sb.g_r, sa.g_r, atol=1e-12)
    np.testing.assert_allclose(sb.v_r, sa.v_r / 4, atol=1e-15)
    np.testing.assert_allclose(sb.eta_r, sa.eta_r, atol=1e-12)
    np.testing.assert_allclose(sb.eta_r_dot, sa.eta_r_dot / 4, atol=1e-12)


@pytest.mark.parametrize("mode", ["continuous", "zoh"])
def test_closed_loop_traces_the_same_path_at_s_1_and_s_4(mode):
    """Same number of control steps per unit of path (rate / s), so the discrete loops match."""
    runs = []
    for s in (1.0, 4.0):
        scen = load_scenario(
            PAPER, {"time_scale": s, "control_rate_hz": 1000.0 / s, "control_mode": mode, "duration": 30.0}
        )
        run, _, _, _ = simulate_scenario(scen)
        assert run.completed
        runs.append(run)
    a, b = runs
    assert a.t.size == b.t.size
    np.testing.assert_allclose(b.t, 4 * a.t, rtol=1e-12)
    dxy = np.linalg.norm(a.g[:, :2] - b.g[:, :2], axis=1).max()
    assert dxy < 1e-8, dxy
    np.testing.assert_allclose(b.phi, a.phi, atol=1e-8)
    np.testing.assert_allclose(b.z, a.z, atol=1e-8)
