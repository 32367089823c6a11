"""Closed-loop behaviour on the exact kinematic model, against what Theorem 1 and Section V say."""

import math
from pathlib import Path

import numpy as np
import pytest

from snakectl.analysis.metrics import breakpoint_jumps, decay_rate
from snakectl.control.tf import TFController, TFControllerSpec
from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario
from snakectl.kinematics.snake import nominal_stance
from snakectl.plants import KinematicPlant
from snakectl.reference.table import Reference, Segment
from snakectl.sim import simulate

PAPER = Path(__file__).resolve().parents[1] / "snakectl" / "scenarios" / "paper_section5.yaml"
#: A forward motion with a slowly ramped turn: eta_r varies all the time.
TURNING = [Segment(0.0, 12.0, (0.4, 0.0, 0.05), (0.0, 0.0, 0.01))]
G0 = np.array([0.3, -0.2, 0.15])
PHI_OFFSET = np.array([0.25, -0.2])


def run(cfg, mode, dt, T):
    """The TF law from G0 and a shape off the nominal one, alpha(0) = argmin ||z(0)||."""
    ref = Reference(TURNING, cfg.gamma, 0.01)
    plant = KinematicPlant(cfg.gamma)
    plant.reset(G0, nominal_stance(cfg.gamma) + PHI_OFFSET)
    result, _ = simulate(plant, TFController(cfg), ref, dt, round(T / dt) + 1, mode=mode)
    return result


def continuous_run(cfg, dt=1e-3, T=12.0):
    return run(cfg, "continuous", dt, T)


def zoh_run(cfg, dt, T=12.0):
    return run(cfg, "zoh", dt, T)


def window(run, t0, t1, values):
    sel = (run.t >= t0) & (run.t < t1)
    return run.t[sel], values[sel]


@pytest.mark.parametrize(("k_g", "k_eta"), [(1.0, 3.0), (2.0, 5.0), (0.5, 1.5)])
def test_z_eta_decays_at_rate_k_eta(k_g, k_eta):
    run = continuous_run(TFControllerSpec(variant="full", k_g=k_g, k_eta=k_eta))
    assert run.completed
    z_eta = np.linalg.norm(run.z[:, 3:], axis=1)
    t_end = math.log(z_eta[0] / 1e-9) / k_eta  # stay above the numerical floor
    rate = decay_rate(*window(run, 0.0, t_end, z_eta))
    assert rate == pytest.approx(k_eta, rel=0.01), rate


@pytest.mark.parametrize(("k_g", "k_eta"), [(1.0, 3.0), (2.0, 5.0), (0.5, 1.5)])
def test_z_decays_at_rate_k_g_with_full_compensation(k_g, k_eta):
    """Once z_eta (rate k_eta > k_g) has died out, ||z|| decays at k_g, while eta_r varies."""
    run = continuous_run(TFControllerSpec(variant="full", k_g=k_g, k_eta=k_eta))
    zn = run.z_norm
    t0 = 8.0 / (k_eta - k_g)  # the z_eta transient is e^-8 of its start
    t1 = min(12.0, t0 + math.log(zn[int(t0 * 1000)] / 1e-9) / k_g)
    assert t1 - t0 > 2.0
    rate = decay_rate(*window(run, t0, t1, zn))
    assert rate == pytest.approx(k_g, rel=0.02), rate


def test_section5_law_does_not_converge_while_eta_r_varies():
    """Without pre-compensation, ||z|| is bounded away from zero when eta_r_dot != 0."""
    run = continuous_run(TFControllerSpec(variant="section5"))
    assert run.completed
    _, zn = window(run, 4.0, 12.0, run.z_norm)
    assert zn.min() > 1e-2
    assert zn.max() < 1.0


def test_zero_order_hold_converges_to_the_continuous_loop_at_first_order():
    cfg = TFControllerSpec(variant="full")
    ref_run = continuous_run(cfg, dt=1e-3, T=3.0)
    errs = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        run = zoh_run(cfg, dt, T=3.0)
        assert run.completed
        stride = round(1e-3 / dt)
        errs.append(np.abs(run.z[::stride] - ref_run.z).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 1.6) & (ratios < 2.5)), (errs, ratios)


@pytest.fixture(scope="module")
def paper_run():
    scen = load_scenario(PAPER)
    assert scen.spec.controller.variant == "section5"
    result, _, _, _ = simulate_scenario(scen)
    return scen, result


def test_paper_run_completes_without_approaching_a_singular_shape(paper_run):
    _, run = paper_run
    assert run.completed, run.stop_message
    assert run.t[-1] == pytest.approx(60.0)
    phi = run.phi
    assert np.abs(phi).max() < math.pi - 0.2
    assert np.abs(phi[:, 0] - phi[:, 1]).min() > 0.2


def test_paper_run_z_is_bounded_but_not_vanishing_while_eta_r_varies(paper_run):
    _, run = paper_run
    _, zn = window(run, 5.0, 21.0, run.z_norm)
    _, zn_after = window(run, 5.5, 21.0, run.z_norm)
    assert zn.max() < 0.5
    assert zn_after.min() > 0.05  # does not vanish (eta_r_dot is not compensated)


def test_paper_run_z_decays_at_k_g_where_eta_r_is_constant(paper_run):
    """On [21, 28) and [28, 37) eta_r is constant and the Section V law is exact: rate k_g
    (windows start after the z_eta transient and end above the integrator floor, ~1e-9)."""
    scen, run = paper_run
    for t0, t1 in ((22.0, 28.0), (29.0, 37.0)):
        rate = decay_rate(*window(run, t0, t1, run.z_norm))
        assert rate == pytest.approx(scen.spec.controller.k_g, rel=0.02), (t0, rate)


def test_paper_run_z_is_continuous_except_where_eta_r_jumps(paper_run):
    _, run = paper_run
    jumps = {j["t"]: j for j in breakpoint_jumps(run, [5, 13, 21, 28, 37, 45, 51, 55])}
    for t in (5.0, 13.0, 21.0, 28.0, 37.0):
        j = jumps[t]
        assert j["jump"] < 2.0 * j["typical_step"] + 1e-9, j
    for t in (45.0, 51.0, 55.0):
        j = jumps[t]
        assert j["jump"] > 0.5 and j["jump"] > 1e4 * j["typical_step"], j
