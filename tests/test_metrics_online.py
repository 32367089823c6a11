"""Metrics folded in chunk by chunk equal those of the whole series; a run that keeps one sample
in N keeps exactly those of the full run, bit for bit."""

import itertools

import numpy as np
import pytest

from snakectl.analysis.metrics import OnlineMetrics, breakpoint_jumps, decay_rate
from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

from conftest import ROOT

PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"


@pytest.fixture(scope="module")
def paper():
    scen = load_scenario(PAPER, {"duration": 30.0})
    run, _, _, _ = simulate_scenario(scen)
    rows = [(a, min(b, scen.duration + scen.dt)) for a, b in scen.rows if a < scen.duration]
    return scen, run, rows


def _folded(run, rows, cuts):
    om = OnlineMetrics(rows)
    edges = [0, *cuts, run.t.size]
    for a, b in itertools.pairwise(edges):
        om(a, run.take(slice(a, b)))
    return om.result()


def test_chunking_does_not_change_the_metrics(paper, rng):
    """Extrema, finals and the boundary jumps are the same numbers whatever the chunks; the decay
    rates agree with the least-squares fit over the whole window to rounding."""
    _, run, rows = paper
    whole = _folded(run, rows, [])
    for _ in range(3):
        cuts = sorted(rng.choice(np.arange(1, run.t.size), size=int(rng.integers(1, 40)), replace=False))
        parts = _folded(run, rows, list(cuts))
        for k in whole:
            if k != "windows":
                assert parts[k] == whole[k], k
        for w, v in zip(whole["windows"], parts["windows"], strict=True):
            assert {k: w[k] for k in w if k != "z_decay_rate"} == {k: v[k] for k in v if k != "z_decay_rate"}
            np.testing.assert_allclose(v["z_decay_rate"], w["z_decay_rate"], rtol=1e-12)


def test_decay_rates_and_jumps_match_their_definitions(paper):
    """Against the whole-array definitions: np.linalg.lstsq of -log ||z|| on t per window, and
    the boundary jumps of :func:`breakpoint_jumps`."""
    _, run, rows = paper
    m = _folded(run, rows, [1000, 5000, 17000])
    zn = run.z_norm
    assert m["windows"], "no window"
    for w in m["windows"]:
        sel = (run.t >= w["t0"]) & (run.t < w["t1"])
        ref = decay_rate(run.t[sel], zn[sel])
        np.testing.assert_allclose(w["z_decay_rate"], ref, rtol=1e-12)
        assert w["z_norm_max"] == zn[sel].max()
        assert w["z_norm_final"] == zn[sel][-1]
    assert m["breakpoints"] == breakpoint_jumps(run, [r[0] for r in rows[1:]])
    assert len(m["breakpoints"]) >= 3  # the boundaries of the first 30 s were crossed


def test_a_decay_rate_equals_the_gain_it_comes_from():
    """A pure exponential exp(-k t) folded in pieces gives k."""
    from snakectl.analysis.metrics import _LineFit

    t = np.linspace(0.0, 40.0, 40001)
    y = 2.5 * t + 0.3  # -log(z) of z = exp(-0.3) exp(-2.5 t)
    fit = _LineFit()
    for a in range(0, t.size, 777):
        fit.add(t[a : a + 777], y[a : a + 777])
    np.testing.assert_allclose(fit.slope(), 2.5, rtol=1e-13)


@pytest.mark.parametrize("mode", ["zoh", "continuous"])
def test_a_strided_run_keeps_exactly_the_samples_of_the_full_run(mode):
    """record_stride keeps k = 0, N, 2N, ... and the last sample, bit for bit, and the chunks a
    sink sees are every sample once, in order."""
    scen = load_scenario(PAPER, {"duration": 20.0, "control_mode": mode})
    full, _, _, _ = simulate_scenario(scen)
    seen = []
    kept, _, _, _ = simulate_scenario(
        scen, record_stride=7, on_chunk=lambda k0, c: seen.append((k0, c.t.size))
    )
    idx = np.append(np.arange(0, full.t.size, 7), full.t.size - 1)
    idx = np.unique(idx)
    np.testing.assert_array_equal(kept.t, full.t[idx])
    assert np.array_equal(kept.state.view(np.uint64), full.state[idx].view(np.uint64))
    assert np.array_equal(kept.ctrl.view(np.uint64), full.ctrl[idx].view(np.uint64))
    assert np.array_equal(kept.ref.g_r, full.ref.g_r[idx])
    assert [k0 for k0, _ in seen] == list(np.cumsum([0] + [m for _, m in seen[:-1]]))
    assert sum(m for _, m in seen) == full.t.size
    assert len(seen) > 1, "the run was not chunked"
