"""The feedback law of Theorem 1 at one instant, its internal state alpha, and alpha(0)."""

import math

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.linalg import expm as scipy_expm

from snakectl.control.base import Observation
from snakectl.control.tf import TFController, TFControllerSpec
from snakectl.control.tf.law import OUT_SIZE, SIGNALS, advance_alpha, control_law, initial_alpha
from snakectl.control.tf.transverse import transverse
from snakectl.kinematics.snake import A_eta, C_matrix, phi_to_eta
from snakectl.lie import se2
from snakectl.lie.so3 import expm, skew


def random_case(rng):
    g = rng.uniform(-0.5, 0.5, 3)
    g_r = rng.uniform(-0.5, 0.5, 3)
    v_r = rng.uniform(-0.6, 0.6, 3)
    eta_r = np.array([1.7, -1.7]) + rng.uniform(-0.4, 0.4, 2)
    eta_r_dot = rng.uniform(-0.5, 0.5, 2)
    th3 = rng.uniform(-np.pi, np.pi)
    Q = expm(rng.normal(size=3))
    return g, g_r, v_r, eta_r, eta_r_dot, th3, Q


def z_rate(cfg, g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q, h=1e-6):
    """Law output at the instant, and dz/dt by moving plant, reference and alpha along their
    velocities under that output (central differences)."""
    cp = cfg.packed()
    out = np.zeros(OUT_SIZE)
    control_law(g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q, cp, out)
    v, om = out[SIGNALS.slice("v")], out[SIGNALS.slice("omega")]

    def z_at(s):
        gg = g + s * (se2.X(g) @ C_matrix(cfg.gamma) @ v)
        eta = phi_to_eta(phi)
        pp = 2 * np.arctan(eta + s * (A_eta(eta) @ v))
        gr = g_r + s * (se2.X(g_r) @ v_r)
        er = eta_r + s * eta_r_dot
        a = np.concatenate([[th3], Q.ravel()])
        advance_alpha(a, om, s)
        o = np.zeros(OUT_SIZE)
        control_law(gg, pp, gr, v_r, er, eta_r_dot, a[0], a[1:].reshape(3, 3).copy(), cp, o)
        return o[SIGNALS.slice("z")]

    return out, (z_at(h) - z_at(-h)) / (2 * h)


def shape_on_tf(cfg, eta_r, th3, Q, offset=(0.0, 0.0)):
    f = transverse(th3, Q, eta_r, cfg.gamma, cfg.tf.packed())[0]
    return 2 * np.arctan(eta_r + f[3:] + np.asarray(offset))


@pytest.mark.parametrize("trial", range(6))
def test_full_law_gives_z_dot_equal_minus_k_z(rng, trial):
    """Theorem 1 with full pre-compensation: on z_eta = 0, z_g_dot = -k_g z_g exactly (27)."""
    cfg = TFControllerSpec(variant="full", k_g=1.3, k_eta=2.5)
    g, g_r, v_r, eta_r, eta_r_dot, th3, Q = random_case(rng)
    phi = shape_on_tf(cfg, eta_r, th3, Q)
    out, zd = z_rate(cfg, g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q)
    z = out[SIGNALS.slice("z")]
    np.testing.assert_allclose(z[3:], 0.0, atol=1e-12)
    np.testing.assert_allclose(zd[:3], -cfg.k_g * z[:3], atol=1e-7)
    np.testing.assert_allclose(zd[3:], 0.0, atol=1e-7)


@pytest.mark.parametrize("trial", range(6))
def test_full_law_gives_z_eta_dot_equal_minus_k_eta_z_eta_off_the_tf(rng, trial):
    """(26): z_eta_dot = -k_eta z_eta whatever z_eta; z_g then has the extra B_v R(z_eta) term."""
    cfg = TFControllerSpec(variant="full", k_eta=2.5)
    g, g_r, v_r, eta_r, eta_r_dot, th3, Q = random_case(rng)
    phi = shape_on_tf(cfg, eta_r, th3, Q, offset=rng.uniform(-0.2, 0.2, 2))
    out, zd = z_rate(cfg, g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q)
    z = out[SIGNALS.slice("z")]
    assert np.linalg.norm(z[3:]) > 1e-2
    np.testing.assert_allclose(zd[3:], -cfg.k_eta * z[3:], atol=1e-7)
    assert np.linalg.norm(zd[:3] + cfg.k_g * z[:3]) > 1e-4  # R(z_eta) is really there


def test_section5_law_leaves_exactly_the_eta_r_dot_terms(rng):
    """Without pre-compensation, z_eta_dot = -k_eta z_eta - (I + d_eta_r f_eta) eta_r_dot."""
    cfg = TFControllerSpec(variant="section5")
    for _ in range(5):
        g, g_r, v_r, eta_r, eta_r_dot, th3, Q = random_case(rng)
        phi = shape_on_tf(cfg, eta_r, th3, Q, offset=(0.05, -0.03))
        out, zd = z_rate(cfg, g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q)
        z = out[SIGNALS.slice("z")]
        dfe = transverse(th3, Q, eta_r, cfg.gamma, cfg.tf.packed())[2]
        want = -cfg.k_eta * z[3:] - (eta_r_dot + dfe[3:] @ eta_r_dot)
        np.testing.assert_allclose(zd[3:], want, atol=1e-7)


def test_variants_agree_when_eta_r_is_constant(rng):
    g, g_r, v_r, eta_r, _, th3, Q = random_case(rng)
    phi = shape_on_tf(TFControllerSpec(), eta_r, th3, Q, offset=(0.1, 0.1))
    outs = []
    for variant in ("section5", "full"):
        o = np.zeros(OUT_SIZE)
        control_law(
            g, phi, g_r, v_r, eta_r, np.zeros(2), th3, Q, TFControllerSpec(variant=variant).packed(), o
        )
        outs.append(o)
    np.testing.assert_allclose(outs[0], outs[1], atol=1e-13)


def test_phi_dot_command_is_A_phi_v(rng):
    g, g_r, v_r, eta_r, eta_r_dot, th3, Q = random_case(rng)
    phi = shape_on_tf(TFControllerSpec(), eta_r, th3, Q, offset=(0.1, -0.1))
    o = np.zeros(OUT_SIZE)
    control_law(g, phi, g_r, v_r, eta_r, eta_r_dot, th3, Q, TFControllerSpec().packed(), o)
    v = o[SIGNALS.slice("v")]
    want = np.array(
        [
            math.sin(phi[0]) * v[0] - (1 + math.cos(phi[0])) * v[1],
            -math.sin(phi[1]) * v[0] + (1 + math.cos(phi[1])) * v[1],
        ]
    )
    np.testing.assert_allclose(o[SIGNALS.slice("phi_dot_cmd")], want, atol=1e-12)


def test_advance_alpha_is_the_exact_flow_and_stays_on_s1_x_so3(rng):
    a = np.concatenate([[3.0], expm(np.array([0.4, 0.1, -2.0])).ravel()])
    om = np.array([2.0, 0.3, -0.7, 1.1])
    b = a.copy()
    advance_alpha(b, om, 0.25)
    Q_want = a[1:].reshape(3, 3) @ scipy_expm(skew(om[1:]) * 0.25)
    np.testing.assert_allclose(b[1:].reshape(3, 3), Q_want, atol=1e-13)
    assert b[0] == pytest.approx(se2.wrap_angle(3.0 + 0.5))
    # a long random walk: Q stays orthonormal with det +1, theta3 stays in (-pi, pi]
    for _ in range(100_000):
        advance_alpha(b, rng.normal(size=4) * 20.0, 1e-3)
    Q = b[1:].reshape(3, 3)
    assert np.abs(Q.T @ Q - np.eye(3)).max() < 1e-13
    assert np.linalg.det(Q) == pytest.approx(1.0, abs=1e-13)
    assert -np.pi < b[0] <= np.pi


def test_initial_alpha_is_deterministic_and_a_local_minimum(rng):
    cfg = TFControllerSpec()
    g0, g_r0, eta_r0 = np.array([0.2, -0.1, 0.05]), np.zeros(3), np.array([1.7320508, -1.7320508])
    phi0 = np.array([2.0, -2.2])
    a1, z1 = initial_alpha(g0, phi0, g_r0, eta_r0, cfg)
    a2, z2 = initial_alpha(g0, phi0, g_r0, eta_r0, cfg)
    np.testing.assert_array_equal(a1, a2)
    assert z1 == z2

    def znorm(a):
        ctl = TFController(cfg)
        ctl.set_alpha(a)
        obs = Observation(0.0, g0, phi0, np.zeros(2), g_r0, np.zeros(3), eta_r0, np.zeros(2))
        out = ctl.command(obs, 0.0)
        return np.linalg.norm(out[SIGNALS.slice("z")])

    assert znorm(a1) == pytest.approx(z1, rel=1e-12)
    for _ in range(30):  # no nearby alpha is better
        b = a1.copy()
        advance_alpha(b, rng.normal(size=4), 1e-3)
        assert znorm(b) >= z1 - 1e-12


@pytest.mark.parametrize(
    "bad",
    [
        {"gamma": 0.0},
        {"gamma": math.pi / 2},
        {"k_g": 0.0},
        {"k_eta": -1.0},
        {"variant": "other"},
        {"tf": {"eps": 0.0}},
        {"tf": {"d2": float("nan")}},
    ],
)
def test_config_validation(bad):
    with pytest.raises(ValidationError):
        TFControllerSpec(**bad)
