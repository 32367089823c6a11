"""Unit tests for snakectl.lie.se2: the group law, its differentials and eqs (1)-(2) of the paper."""

from __future__ import annotations

import math

import numpy as np

from snakectl.lie.se2 import X, compose, dL, dR, inverse, rotation, wrap_angle

N_SAMPLES = 50
E = np.zeros(3)
FD_H = 1e-6


def _elements(rng, n=N_SAMPLES):
    """n random elements: positions in [-5, 5], angles in [-pi, pi] and, for a fifth, beyond."""
    g = np.empty((n, 3))
    g[:, :2] = rng.uniform(-5.0, 5.0, size=(n, 2))
    g[:, 2] = rng.uniform(-math.pi, math.pi, size=n)
    k = n // 5
    g[:k, 2] = rng.uniform(math.pi, 4.0 * math.pi, size=k) * rng.choice([-1.0, 1.0], size=k)
    return g


def _close_mod_2pi(a, b, atol):
    """Element-wise closeness of two SE(2) elements, angles compared modulo 2 pi."""
    a = np.asarray(a)
    b = np.asarray(b)
    np.testing.assert_allclose(a[:2], b[:2], rtol=0, atol=atol)
    assert abs(wrap_angle(float(a[2] - b[2]))) <= atol, (a, b)


def _homogeneous(g):
    m = np.eye(3)
    c, s = math.cos(g[2]), math.sin(g[2])
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 2] = g[:2]
    return m


def _jacobian_fd(f, x, h=FD_H):
    """Central-difference Jacobian of f at x."""
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.size):
        dx = np.zeros_like(x)
        dx[i] = h
        cols.append((f(x + dx) - f(x - dx)) / (2.0 * h))
    return np.stack(cols, axis=1)


# --------------------------------------------------------------------------- group law


def test_sample_angles_cover_beyond_pi(rng):
    g = _elements(rng)
    assert np.any(np.abs(g[:, 2]) > math.pi)
    assert np.any(np.abs(g[:, 2]) < math.pi)


def test_compose_associative(rng):
    a, b, c = _elements(rng), _elements(rng), _elements(rng)
    for g1, g2, g3 in zip(a, b, c, strict=True):
        left = compose(compose(g1, g2), g3)
        right = compose(g1, compose(g2, g3))
        np.testing.assert_allclose(left, right, rtol=0, atol=1e-12)


def test_identity(rng):
    for g in _elements(rng):
        np.testing.assert_allclose(compose(g, E), g, rtol=0, atol=1e-15)
        np.testing.assert_allclose(compose(E, g), g, rtol=0, atol=1e-15)


def test_inverse_both_sides(rng):
    for g in _elements(rng):
        gi = inverse(g)
        _close_mod_2pi(compose(g, gi), E, atol=1e-13)
        _close_mod_2pi(compose(gi, g), E, atol=1e-13)


def test_inverse_of_product(rng):
    for g1, g2 in zip(_elements(rng), _elements(rng), strict=True):
        lhs = inverse(compose(g1, g2))
        rhs = compose(inverse(g2), inverse(g1))
        _close_mod_2pi(lhs, rhs, atol=1e-12)


def test_compose_matches_homogeneous_matrices(rng):
    for g1, g2 in zip(_elements(rng), _elements(rng), strict=True):
        m = _homogeneous(g1) @ _homogeneous(g2)
        g = compose(g1, g2)
        np.testing.assert_allclose(_homogeneous(g), m, rtol=0, atol=1e-12)
        np.testing.assert_allclose(m[2], [0.0, 0.0, 1.0], atol=0)
        # the angle is added on the real line, not wrapped
        assert g[2] == g1[2] + g2[2]


def test_inverse_matches_matrix_inverse(rng):
    for g in _elements(rng):
        np.testing.assert_allclose(
            _homogeneous(inverse(g)), np.linalg.inv(_homogeneous(g)), rtol=0, atol=1e-12
        )


def test_rotation_matrix(rng):
    for g in _elements(rng):
        np.testing.assert_allclose(rotation(g[2]), _homogeneous(g)[:2, :2], rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- differentials


def test_dL_is_jacobian_of_left_translation(rng):
    for g1, g2 in zip(_elements(rng), _elements(rng), strict=True):
        fd = _jacobian_fd(lambda x, g1=g1: compose(g1, x), g2)
        np.testing.assert_allclose(dL(g1), fd, rtol=0, atol=1e-8)


def test_dR_is_jacobian_of_right_translation(rng):
    for g1, g2 in zip(_elements(rng), _elements(rng), strict=True):
        fd = _jacobian_fd(lambda x, g2=g2: compose(x, g2), g1)
        np.testing.assert_allclose(dR(g2, g1), fd, rtol=0, atol=1e-8)


def test_dR_depends_on_point_through_angle_only(rng):
    g2 = _elements(rng, 1)[0]
    g1 = _elements(rng, 1)[0]
    shifted = g1 + np.array([3.0, -2.0, 0.0])
    np.testing.assert_array_equal(dR(g2, g1), dR(g2, shifted))
    # but not independent of the angle
    assert not np.allclose(dR(g2, g1), dR(g2, g1 + np.array([0.0, 0.0, 0.7])))


def test_X_maps_body_velocity_to_coordinate_rate(rng):
    for g in _elements(rng):
        v = rng.uniform(-2.0, 2.0, size=3)
        fd = (compose(g, FD_H * v) - compose(g, -FD_H * v)) / (2.0 * FD_H)
        np.testing.assert_allclose(X(g) @ v, fd, rtol=0, atol=1e-8)


# --------------------------------------------------------------------------- wrap_angle


def test_wrap_angle_range_and_congruence(rng):
    a = np.concatenate(
        [
            rng.uniform(-50.0, 50.0, size=200),
            np.array([0.0, 1e-300, -1e-300, 2 * math.pi, -2 * math.pi, 3 * math.pi, -3 * math.pi]),
            np.nextafter(math.pi, 0.0) + np.zeros(1),
            np.nextafter(-math.pi, 0.0) + np.zeros(1),
        ]
    )
    for x in a:
        w = wrap_angle(float(x))
        assert -math.pi < w <= math.pi, (x, w)
        k = (x - w) / (2.0 * math.pi)
        assert abs(k - round(k)) < 1e-12, (x, w, k)


def test_wrap_angle_at_pi():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(1.0) == 1.0
    assert wrap_angle(-1.0) == -1.0


# --------------------------------------------------------------------------- eqs (1) and (2)


def _poly_curve(coeffs):
    """A smooth SE(2) curve whose three coordinates are polynomials in t (coeffs: (3, deg+1))."""

    def g(t):
        return np.array([np.polyval(c, t) for c in coeffs])

    def g_dot(t):
        return np.array([np.polyval(np.polyder(c), t) for c in coeffs])

    return g, g_dot


def _random_curves(rng, n=N_SAMPLES):
    for _ in range(n):
        yield (
            _poly_curve(rng.uniform(-2.0, 2.0, size=(3, 4))),
            _poly_curve(rng.uniform(-2.0, 2.0, size=(3, 4))),
            rng.uniform(-1.5, 1.5),
        )


def test_eq1_derivative_of_g_f_inverse(rng):
    for (g, g_dot), (f, f_dot), t in _random_curves(rng):

        def prod(s, g=g, f=f):
            return compose(g(s), inverse(f(s)))

        fd = (prod(t + FD_H) - prod(t - FD_H)) / (2.0 * FD_H)
        gt, ft = g(t), f(t)
        h = compose(gt, inverse(ft))
        rhs = dR(inverse(ft), gt) @ (g_dot(t) - dL(h) @ f_dot(t))
        # rounding in the difference quotient scales with the size of the curve and its rate
        scale = 1.0 + np.abs(h).max() + np.abs(fd).max()
        np.testing.assert_allclose(rhs, fd, rtol=0, atol=1e-8 * scale)


def test_eq2_derivative_of_h_inverse_g(rng):
    for (g, g_dot), (h, h_dot), t in _random_curves(rng):

        def prod(s, g=g, h=h):
            return compose(inverse(h(s)), g(s))

        fd = (prod(t + FD_H) - prod(t - FD_H)) / (2.0 * FD_H)
        gt, ht = g(t), h(t)
        hi = inverse(ht)
        rhs = dL(hi) @ g_dot(t) - dR(compose(hi, gt), E) @ dL(hi) @ h_dot(t)
        scale = 1.0 + np.abs(prod(t)).max() + np.abs(fd).max()
        np.testing.assert_allclose(rhs, fd, rtol=0, atol=1e-8 * scale)
