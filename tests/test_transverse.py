"""The transverse function of Theorem 2 / Section V and its closed-form derivatives."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from snakectl.control.tf.spec import TFSpec
from snakectl.control.tf.transverse import nu, tau, transverse
from snakectl.kinematics.error_system import fields
from snakectl.lie.so3 import expm

GAMMA = math.pi / 3
PAPER = TFSpec()
SHAPED = TFSpec(eps=0.6, eps31=0.5, eps32=0.7, eps54=0.3, d2=1.5, d3=0.8)


def random_alpha(rng):
    return rng.uniform(-np.pi, np.pi), expm(rng.normal(size=3) * 1.5)


def flow_ode(a, xi0, eta_r):
    sol = solve_ivp(
        lambda _, x: fields(x, eta_r, GAMMA) @ a, (0.0, 1.0), xi0, method="DOP853", rtol=1e-13, atol=1e-13
    )
    return sol.y[:, -1]


def test_tau_and_nu_are_the_printed_formulas():
    p = SHAPED
    th = 0.7
    s, c = math.sin(th), math.cos(th)
    e = p.eps
    delta = np.array([e, e, e**2, e**3, e**3])
    want_tau = delta * np.array(
        [p.eps31 * s, p.eps32 * c, 0.0, p.eps31**2 * p.eps32 / 3 * c, -p.eps31 * p.eps32**2 / 3 * s]
    )
    np.testing.assert_allclose(tau(th, p.packed())[0], want_tau, atol=1e-15)
    Q = expm(np.array([0.3, -1.1, 0.4]))
    P = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
    want_nu = delta * np.concatenate(
        [
            p.eps54 * np.diag([1.0, p.d2, p.d3]) @ Q[:, 0],
            p.eps54**2 / 2 * P @ np.diag([p.d2 * p.d3, p.d3, p.d2]) @ Q[:, 2],
        ]
    )
    np.testing.assert_allclose(nu(Q, p.packed())[0], want_nu, atol=1e-15)


def test_unshaped_parameters_give_equation_33():
    e3 = 0.5
    p = TFSpec(eps=0.8, eps31=e3, eps32=e3, eps54=e3, d2=1.0, d3=1.0)
    th = -1.3
    d = np.array([0.8, 0.8, 0.64, 0.512, 0.512])
    want = d * np.array(
        [e3 * math.sin(th), e3 * math.cos(th), 0, e3**3 / 3 * math.cos(th), -(e3**3) / 3 * math.sin(th)]
    )
    np.testing.assert_allclose(tau(th, p.packed())[0], want, atol=1e-15)


@pytest.mark.parametrize("params", [PAPER, SHAPED])
def test_f_is_the_composition_of_the_two_flows(rng, params):
    """f = exp(Z tau, exp(Z nu, 0)) against an adaptive ODE solution of both flows."""
    for _ in range(5):
        th, Q = random_alpha(rng)
        eta_r = rng.uniform(-2.5, 2.5, 2)
        f = transverse(th, Q, eta_r, GAMMA, params.packed())[0]
        mid = flow_ode(nu(Q, params.packed())[0], np.zeros(5), eta_r)
        want = flow_ode(tau(th, params.packed())[0], mid, eta_r)
        np.testing.assert_allclose(f, want, atol=1e-9, rtol=0)


@pytest.mark.parametrize("params", [PAPER, SHAPED])
def test_d_alpha_f_Y_matches_finite_differences(rng, params):
    prm = params.packed()
    h = 1e-6
    for _ in range(8):
        th, Q = random_alpha(rng)
        eta_r = rng.uniform(-2.5, 2.5, 2)
        _, dfY, _ = transverse(th, Q, eta_r, GAMMA, prm)
        fd = np.empty((5, 4))
        fd[:, 0] = (
            transverse(th + h, Q, eta_r, GAMMA, prm)[0] - transverse(th - h, Q, eta_r, GAMMA, prm)[0]
        ) / (2 * h)
        for k in range(3):
            w = np.zeros(3)
            w[k] = h
            fd[:, 1 + k] = (
                transverse(th, Q @ expm(w), eta_r, GAMMA, prm)[0]
                - transverse(th, Q @ expm(-w), eta_r, GAMMA, prm)[0]
            ) / (2 * h)
        np.testing.assert_allclose(dfY, fd, atol=1e-8)


@pytest.mark.parametrize("params", [PAPER, SHAPED])
def test_d_eta_r_f_matches_finite_differences_and_spares_se2(rng, params):
    prm = params.packed()
    h = 1e-6
    for _ in range(8):
        th, Q = random_alpha(rng)
        eta_r = rng.uniform(-2.5, 2.5, 2)
        _, _, dfe = transverse(th, Q, eta_r, GAMMA, prm)
        fd = np.empty((5, 2))
        for i in range(2):
            e = np.zeros(2)
            e[i] = h
            fd[:, i] = (
                transverse(th, Q, eta_r + e, GAMMA, prm)[0] - transverse(th, Q, eta_r - e, GAMMA, prm)[0]
            ) / (2 * h)
        np.testing.assert_allclose(dfe, fd, atol=1e-8)
        assert np.all(dfe[:3] == 0.0)  # f_g does not depend on eta_r


def test_f_shrinks_with_eps(rng):
    """max |f| over alpha is O(eps): the practical-stabilisation set shrinks to the origin."""
    eta_r = np.array([1.7, -1.7])
    alphas = [random_alpha(rng) for _ in range(200)]
    sizes = []
    for eps in (0.4, 0.2, 0.1, 0.05):
        prm = TFSpec(eps=eps).packed()
        sizes.append(max(np.abs(transverse(th, Q, eta_r, GAMMA, prm)[0]).max() for th, Q in alphas))
    ratios = np.array(sizes[:-1]) / np.array(sizes[1:])
    assert np.all(ratios > 1.8) and np.all(ratios < 2.2), ratios


def test_small_eps_function_is_transverse():
    """Theorem 2, item 1: for small eps, f is transverse. The bracket directions are scaled by
    up to eps^3 (Delta_eps), so the margin of H scales as eps^3: sigma_min / eps^3 must stay
    bounded away from zero as eps -> 0, on a dense sample of alpha."""
    from snakectl.control.tf.certificate import certify

    scaled = []
    for eps in (0.2, 0.1, 0.05):
        p = TFSpec(eps=eps, eps31=0.5, eps32=0.5, eps54=0.5, d2=1.0, d3=1.0)
        cert = certify(p, GAMMA, [[math.sqrt(3), -math.sqrt(3)]], n_theta=16, n_rot=256)
        assert cert.gap_min > 1.0
        scaled.append(cert.sigma_min / eps**3)
    assert min(scaled) > 0.01, scaled
    assert max(scaled) / min(scaled) < 1.1, scaled
