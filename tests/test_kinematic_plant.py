"""Unit tests for snakectl.plants.kinematic: the exact kinematic model under a zero-order hold."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from snakectl.kinematics.snake import C_matrix, body_velocity, det_A_phi
from snakectl.lie.se2 import X
from snakectl.plants import STATE_SIZE, KinematicPlant, PlantError

GAMMA = math.pi / 3
DET_MARGIN = 0.3  # keep test paths this far (in |det A_phi|) from the singular shapes


def _min_det_on_path(phi0, u, dt, n=2001):
    s = np.linspace(0.0, dt, n)
    return min(abs(det_A_phi(phi0 + u * si)) for si in s)


def _hold_cases(rng, dt, n, umax=30.0):
    """Random (g0, phi0, u) whose linear shape path over dt stays clear of the singular shapes."""
    cases = []
    while len(cases) < n:
        g0 = np.array([*rng.uniform(-3.0, 3.0, size=2), rng.uniform(-math.pi, math.pi)])
        phi0 = rng.uniform(-2.5, 2.5, size=2)
        u = rng.uniform(-umax, umax, size=2)
        if _min_det_on_path(phi0, u, dt) > DET_MARGIN:
            cases.append((g0, phi0, u))
    # the largest rates must be represented
    assert max(np.abs(c[2]).max() for c in cases) > 0.8 * umax
    return cases


def _pose_ode(phi_of_t, u_of_t):
    C = C_matrix(GAMMA)

    def rhs(t, g):
        return X(g) @ C @ body_velocity(phi_of_t(t), u_of_t(t))

    return rhs


def _solve_hold(g0, phi0, u, dt):
    rhs = _pose_ode(lambda t: phi0 + u * t, lambda t: u)
    sol = solve_ivp(rhs, (0.0, dt), g0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert sol.success
    return sol.y[:, -1]


def _observe(plant):
    out = np.full(STATE_SIZE, np.nan)
    plant.observe(out)
    return out


@pytest.mark.parametrize(("dt", "tol"), [(1e-3, 1e-10), (0.05, 1e-8)])
def test_single_hold_matches_solve_ivp(rng, dt, tol):
    worst = moved = 0.0
    for g0, phi0, u in _hold_cases(rng, dt, 20):
        plant = KinematicPlant(GAMMA)
        plant.reset(g0, phi0)
        s0 = _observe(plant)
        np.testing.assert_array_equal(s0, [*g0, *phi0, 0.0, 0.0])
        plant.step(u, dt)
        s = _observe(plant)
        np.testing.assert_allclose(s[3:5], phi0 + u * dt, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(s[5:7], u)
        assert plant.time == dt
        expected = _solve_hold(g0, phi0, u, dt)
        err = np.abs(s[:3] - expected).max()
        worst = max(worst, err)
        moved = max(moved, np.abs(s[:3] - g0).max())
        assert err < tol, f"pose error {err:.3e} after one hold of {dt} s with u={u}, phi0={phi0}"
    # the pose really moved, so the comparison is not vacuous
    assert moved > 1e3 * tol, (moved, worst)


def test_many_holds_match_one_integration():
    dt, n = 1e-3, 2000
    g0 = np.array([0.5, -1.0, 0.3])
    phi0 = np.array([0.8, -0.8])
    times = dt * np.arange(n)
    u = np.stack([2.0 * np.sin(3.0 * times), 1.5 * np.cos(2.0 * times) - 0.5], axis=1)

    plant = KinematicPlant(GAMMA)
    plant.reset(g0, phi0)
    for k in range(n):
        plant.step(u[k], dt)
    s = _observe(plant)

    # the same piecewise-constant input, integrated as one trajectory (g, phi) by DOP853,
    # restarted at every hold boundary where the input jumps
    def rhs(t, y, uk):
        return np.concatenate([X(y[:3]) @ C_matrix(GAMMA) @ body_velocity(y[3:], uk), uk])

    y = np.concatenate([g0, phi0])
    det_min = np.inf
    for k in range(n):
        sol = solve_ivp(
            rhs, (times[k], times[k] + dt), y, method="DOP853", rtol=1e-12, atol=1e-12, args=(u[k],)
        )
        assert sol.success
        y = sol.y[:, -1]
        det_min = min(det_min, abs(det_A_phi(y[3:])))
    assert det_min > DET_MARGIN
    err = np.abs(s[:5] - y).max()
    assert err < 1e-8, f"state error {err:.3e} after {n} holds of {dt} s"
    np.testing.assert_array_equal(s[5:7], u[-1])
    assert abs(plant.time - n * dt) < 1e-12
    assert np.abs(s[:3] - g0).max() > 0.1


def test_zero_rate_holds_still():
    plant = KinematicPlant(GAMMA)
    g0, phi0 = np.array([1.0, 2.0, 3.0]), np.array([0.4, -0.9])
    plant.reset(g0, phi0)
    plant.step(np.zeros(2), 0.1)
    np.testing.assert_array_equal(_observe(plant), [*g0, *phi0, 0.0, 0.0])


def test_drive_into_singular_shape_raises():
    plant = KinematicPlant(GAMMA)
    plant.reset(np.zeros(3), np.array([0.3, -0.3]))
    with pytest.raises(PlantError) as exc:
        plant.step(np.array([-10.0, 10.0]), 0.1)
    assert exc.value.reason == "singular_shape"


@pytest.mark.parametrize(
    ("phi0", "u"),
    [
        pytest.param((0.3, -0.3001), (-10.0, 10.0), id="phi1=phi2-a"),
        pytest.param((0.3, -0.30013), (-10.0, 10.0), id="phi1=phi2-b"),
        pytest.param((0.31, -0.3), (-10.0, 10.0), id="phi1=phi2-c"),
        pytest.param((3.0, 0.0), (2.0, 0.0), id="phi1=pi"),
        pytest.param((0.3, -3.05), (0.0, -2.0), id="phi2=-pi"),
    ],
)
def test_drive_through_singular_shape_between_nodes_raises(phi0, u):
    # the shape passes through a singular set inside the hold (det A_phi changes sign), but not
    # exactly at one of the RK4 nodes; the body velocity A_phi^-1 u is unbounded on the way
    phi0, u = np.array(phi0), np.array(u)
    assert det_A_phi(phi0) * det_A_phi(phi0 + u * 0.1) < 0.0
    plant = KinematicPlant(GAMMA)
    plant.reset(np.zeros(3), phi0)
    with pytest.raises(PlantError) as exc:
        plant.step(u, 0.1)
    assert exc.value.reason == "singular_shape"


@pytest.mark.parametrize("phi0", [(0.5, 0.5), (math.pi, 0.2), (-0.4, -math.pi)])
def test_reset_at_singular_shape_raises(phi0):
    plant = KinematicPlant(GAMMA)
    with pytest.raises(PlantError) as exc:
        plant.reset(np.zeros(3), np.array(phi0))
    assert exc.value.reason == "singular_shape"


def test_reset_clears_previous_run():
    plant = KinematicPlant(GAMMA)
    plant.reset(np.zeros(3), np.array([0.5, -0.5]))
    plant.step(np.array([1.0, 2.0]), 0.05)
    plant.reset(np.array([1.0, 1.0, 1.0]), np.array([0.2, -0.7]))
    np.testing.assert_array_equal(_observe(plant), [1.0, 1.0, 1.0, 0.2, -0.7, 0.0, 0.0])
    assert plant.time == 0.0


def test_observe_fills_state_layout():
    assert STATE_SIZE == 7
    plant = KinematicPlant(GAMMA)
    plant.reset(np.array([1.5, -2.5, 0.25]), np.array([0.6, -1.1]))
    u = np.array([0.7, -0.4])
    plant.step(u, 0.02)
    out = np.full(7, np.nan)
    assert plant.observe(out) is None
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(out[3:5], [0.6 + 0.7 * 0.02, -1.1 - 0.4 * 0.02], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(out[5:7], u)
    expected = _solve_hold(np.array([1.5, -2.5, 0.25]), np.array([0.6, -1.1]), u, 0.02)
    np.testing.assert_allclose(out[:3], expected, rtol=0, atol=1e-10)
    # observe() copies: writing to the output does not change the plant
    kept = out.copy()
    out[:] = 0.0
    np.testing.assert_array_equal(_observe(plant), kept)
