"""The error system's fields, their brackets, Proposition 1, and the closed-form flows."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from snakectl.kinematics.error_system import fields, flow, flow_jacobians, p_g
from snakectl.kinematics.snake import A_eta, C_matrix
from snakectl.lie import se2

GAMMA = math.pi / 3


def jac_fd(fun, x, h=1e-6):
    x = np.asarray(x, float)
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((fun(x + e) - fun(x - e)) / (2 * h))
    return np.stack(cols, axis=1)


def bracket(Xf, Yf, x):
    """[X, Y](x) = (dY/dx) X - (dX/dx) Y."""
    return jac_fd(Yf, x) @ Xf(x) - jac_fd(Xf, x) @ Yf(x)


def Zi(i, eta_r):
    return lambda xi: fields(np.asarray(xi, float), eta_r, GAMMA)[:, i]


@pytest.mark.parametrize("trial", range(10))
def test_brackets_match_the_closed_forms(rng, trial):
    xi = rng.uniform(-2, 2, 5)
    eta_r = rng.uniform(-3, 3, 2)
    Z = fields(xi, eta_r, GAMMA)
    np.testing.assert_allclose(bracket(Zi(0, eta_r), Zi(1, eta_r), xi), Z[:, 2], atol=1e-8)
    np.testing.assert_allclose(bracket(Zi(0, eta_r), Zi(2, eta_r), xi), Z[:, 3], atol=1e-8)
    np.testing.assert_allclose(bracket(Zi(1, eta_r), Zi(2, eta_r), xi), Z[:, 4], atol=1e-8)


def test_fields_one_and_two_are_the_error_system(rng):
    """Z1 v1 + Z2 v2 is the rate of (g~, eta~) under (17) with eta_r frozen."""
    for _ in range(10):
        xi = rng.uniform(-2, 2, 5)
        eta_r = rng.uniform(-3, 3, 2)
        v = rng.uniform(-1, 1, 2)
        rate = np.concatenate([se2.X(xi[:3]) @ C_matrix(GAMMA) @ v, A_eta(eta_r + xi[3:]) @ v])
        np.testing.assert_allclose(fields(xi, eta_r, GAMMA)[:, :2] @ v, rate, atol=1e-14)


@pytest.mark.parametrize("eta_r", [(1.7, -1.7), (2.0, 0.5), (-0.3, 0.9), (0.4, 0.4), (-1.2, -1.2)])
def test_brackets_span_at_zero_iff_eta_r_differ(eta_r):
    eta_r = np.array(eta_r)
    Z0 = fields(np.zeros(5), eta_r, GAMMA)
    assert abs(np.linalg.det(Z0)) == pytest.approx(abs(eta_r[0] - eta_r[1]), abs=1e-12)
    rank = np.linalg.matrix_rank(Z0, tol=1e-10)
    assert rank == (5 if eta_r[0] != eta_r[1] else 4)


def test_proposition_1_with_the_bracket_convention(rng):
    """xi_r_dot = c1 Z1 + c2 Z2 + c3 [Z1, Z2] with c3 = -v_r1 sin gamma*, for eta_r of (36)."""
    for _ in range(10):
        v1, w = rng.uniform(0.2, 2.0), rng.uniform(-1, 1)
        g_r = rng.uniform(-3, 3, 3)
        eta_r = np.array(
            [math.tan(GAMMA) + w / (v1 * math.cos(GAMMA)), -math.tan(GAMMA) + w / (v1 * math.cos(GAMMA))]
        )
        xi_r = np.concatenate([g_r, eta_r])
        Zb = fields(xi_r, np.zeros(2), GAMMA)  # the fields of (14) themselves
        rate = np.concatenate([se2.X(g_r) @ np.array([v1, 0.0, w]), np.zeros(2)])
        c = np.array([v1 * math.cos(GAMMA), w, -v1 * math.sin(GAMMA)])
        np.testing.assert_allclose(Zb[:, :3] @ c, rate, atol=1e-12)


def test_p_g_is_the_rate_of_the_pose_error_under_reference_motion(rng):
    for _ in range(10):
        g = rng.uniform(-2, 2, 3)
        g_r = rng.uniform(-2, 2, 3)
        v_r = rng.uniform(-1, 1, 3)

        def gt(h):
            gr = se2.compose(g_r, h * v_r)  # a curve through g_r with body velocity v_r
            return se2.compose(se2.inverse(gr), g)

        h = 1e-6
        fd = (gt(h) - gt(-h)) / (2 * h)
        np.testing.assert_allclose(fd, p_g(gt(0.0), v_r), atol=1e-8)


def _flow_ode(a, xi0, eta_r):
    def rhs(_, x):
        return fields(x, eta_r, GAMMA) @ a

    sol = solve_ivp(rhs, (0.0, 1.0), xi0, method="DOP853", rtol=1e-13, atol=1e-13)
    return sol.y[:, -1]


@pytest.mark.parametrize("trial", range(12))
def test_closed_form_flow_matches_numerical_ode(rng, trial):
    a = rng.uniform(-1.5, 1.5, 5)
    if trial % 3 == 1:
        a[0] *= 1e-3  # below the series threshold of E(a1)
    if trial % 3 == 2:
        a[1] *= 1e-3  # below the series threshold of S(a2)
    xi0 = rng.uniform(-1, 1, 5)
    eta_r = rng.uniform(-2, 2, 2)
    np.testing.assert_allclose(flow(a, xi0, eta_r, GAMMA), _flow_ode(a, xi0, eta_r), atol=1e-9, rtol=0)


def test_flow_with_zero_coefficients_is_identity_and_exact_at_zero(rng):
    xi0 = rng.uniform(-1, 1, 5)
    eta_r = rng.uniform(-2, 2, 2)
    np.testing.assert_array_equal(flow(np.zeros(5), xi0, eta_r, GAMMA), xi0)


@pytest.mark.parametrize("trial", range(8))
def test_flow_jacobians_match_finite_differences(rng, trial):
    a = rng.uniform(-1.5, 1.5, 5)
    if trial % 4 == 1:
        a[0] = 0.03  # series branch
    if trial % 4 == 2:
        a[1] = -0.02
    xi0 = rng.uniform(-1, 1, 5)
    eta_r = rng.uniform(-2, 2, 2)
    _, d_xi0, d_a, d_eta = flow_jacobians(a, xi0, eta_r, GAMMA)
    np.testing.assert_allclose(d_xi0, jac_fd(lambda x: flow(a, x, eta_r, GAMMA), xi0), atol=1e-8)
    np.testing.assert_allclose(d_a, jac_fd(lambda b: flow(b, xi0, eta_r, GAMMA), a), atol=1e-8)
    np.testing.assert_allclose(d_eta, jac_fd(lambda e: flow(a, xi0, e, GAMMA), eta_r), atol=1e-8)


def test_series_and_closed_form_branches_join_smoothly(rng):
    """The scalar functions switch formula at |u| = 0.05; the flow must not notice."""
    xi0 = rng.uniform(-1, 1, 5)
    eta_r = np.array([1.0, -0.5])
    base = rng.uniform(-1, 1, 5)
    for idx in (0, 1):
        vals = []
        for u in (0.05 - 1e-12, 0.05 + 1e-12):
            a = base.copy()
            a[idx] = u
            vals.append(flow(a, xi0, eta_r, GAMMA))
        np.testing.assert_allclose(vals[0], vals[1], atol=1e-13)
