"""Metrics folded in chunk by chunk equal those of the whole series; a run that keeps one sample
in N keeps exactly those of the full run, bit for bit; the metric terms compose into the block
of the record, key for key and in its order."""

import itertools
import json
from typing import Literal

import numpy as np
import pytest

import snakectl
from snakectl.analysis import checks
from snakectl.analysis.metrics import (
    BUILTIN,
    MetricTermError,
    OnlineMetrics,
    breakpoint_jumps,
    decay_rate,
    registered_terms,
)
from snakectl.io.loading import load_scenario
from snakectl.io.run import simulate_scenario

from conftest import ROOT

PAPER = ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"
RECORD = json.loads((ROOT / "tests" / "data" / "scenario_metrics.json").read_text())["scenarios"]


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


def test_the_terms_give_the_keys_of_the_record_in_its_order(paper):
    """Without a plugin, the block is the built-in terms' keys, in the order of the record."""
    _, run, rows = paper
    builtin, others = registered_terms()
    assert [e.type for e in builtin] == list(BUILTIN) and others == ()
    assert list(_folded(run, rows, [777])) == list(RECORD["paper_section5"]["metrics"])
    pushed = OnlineMetrics(rows, ctrl_limit=40.0, pushes=[(1.0, 1.2)], dt=5e-4)
    pushed.add(run.take(slice(0, 4000)))
    assert list(pushed.result()) == [k for k in RECORD["robust_push"]["metrics"] if k != "slip"]
    assert list(pushed.command_stats()) == ["command_saturated_fraction", "rate_tracking_error_rms_rad_s"]
    with pytest.raises(ValueError, match="ctrl_limit"):
        OnlineMetrics(rows).command_stats()


def test_the_bounds_expect_accepts_are_those_the_terms_declare():
    """The names a bound may take, built from the terms' specs, are those of before the terms."""
    assert checks.METRICS == (
        "position_error_max_m",
        "position_error_final_m",
        "heading_error_max_rad",
        "phi_abs_max_rad",
        "phi_gap_min_rad",
        "phi_dot_abs_max_rad_s",
    )
    assert checks.Z_METRICS == ("z_norm_max", "z_norm_final")
    assert checks.APPLIED_METRICS == ("phi_dot_applied_abs_max_rad_s", "phi_dot_applied_slew_max_rad_s2")
    assert checks.PUSH_METRICS == ("push_recovery_s_max", "push_z_peak_max")


class _Spec(snakectl.MetricSpec):
    type: Literal["test_term"] = "test_term"
    """``test_term``."""


class _Last(snakectl.MetricTerm):
    """The last instant seen, s, and the samples folded."""

    def __init__(self, spec, context):
        self.t, self.n = None, 0

    def add(self, chunk):
        self.t, self.n = float(chunk.t[-1]), self.n + chunk.t.size

    def result(self):
        return {"t_last_s": self.t, "samples": self.n}


@pytest.mark.parametrize(
    ("factory", "expect"),
    [
        (_Last, "block"),
        (lambda spec, context: None, "no block"),  # the term does not apply to the run
        (lambda spec, context: object(), "refused"),  # not a term
    ],
)
def test_a_registered_term_gets_a_block_of_its_own_after_the_built_in_keys(paper, factory, expect):
    _, run, rows = paper
    snakectl.register("metric", "test_term", _Spec, factory)
    try:
        if expect == "refused":
            with pytest.raises(MetricTermError, match="test_term"):
                OnlineMetrics(rows)
            return
        om = OnlineMetrics(rows)
        for a, b in itertools.pairwise([0, 5000, 9000, run.t.size]):
            om(a, run.take(slice(a, b)))
        m = om.result()
    finally:
        snakectl.unregister("metric", "test_term")
    builtin = list(RECORD["paper_section5"]["metrics"])
    if expect == "no block":
        assert list(m) == builtin and om.blocks == ()
    else:
        assert list(m) == [*builtin, "test_term"] and om.blocks == ("test_term",)
        assert m["test_term"] == {"t_last_s": float(run.t[-1]), "samples": run.t.size}
