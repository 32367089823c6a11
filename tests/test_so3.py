"""Unit tests for snakectl.lie.so3: Rodrigues' exponential, re-orthonormalisation and the SO(3) sample."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.spatial.transform import Rotation

from snakectl.lie.so3 import expm, quaternion_to_matrix, reorthonormalize, skew, super_fibonacci


def _rotation_vectors(rng):
    """Random rotation vectors with norms spread over tiny, small-angle-branch edge, moderate and ~3."""
    dirs = rng.normal(size=(80, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    norms = np.concatenate(
        [
            10.0 ** rng.uniform(-9, -4, size=20),  # Taylor branch (|w| < 1e-4)
            1e-4 * (1.0 + rng.uniform(0.0, 1e-3, size=10)),  # just above the branch switch
            rng.uniform(1e-3, 2.5, size=30),
            rng.uniform(2.9, 3.1, size=20),  # |w| ~ 3, near pi
        ]
    )
    w = dirs * norms[:, None]
    return np.vstack([w, np.zeros((1, 3))])


def _assert_rotation(R, atol=1e-12):
    np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=atol)
    assert abs(np.linalg.det(R) - 1.0) < atol


def _geodesic(R1, R2):
    c = (np.trace(R1.T @ R2) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def test_skew_is_cross_product(rng):
    for _ in range(50):
        w, u = rng.normal(size=3), rng.normal(size=3)
        K = skew(w)
        np.testing.assert_allclose(K @ u, np.cross(w, u), rtol=0, atol=1e-14)
        np.testing.assert_array_equal(K, -K.T)


def test_expm_is_rotation(rng):
    for w in _rotation_vectors(rng):
        _assert_rotation(expm(w))


def test_expm_matches_scipy(rng):
    for w in _rotation_vectors(rng):
        ref = scipy.linalg.expm(skew(w))
        np.testing.assert_allclose(expm(w), ref, rtol=0, atol=1e-12, err_msg=f"|w|={np.linalg.norm(w)}")


def test_expm_zero_is_identity():
    np.testing.assert_array_equal(expm(np.zeros(3)), np.eye(3))


def test_expm_rotates_about_axis_by_its_norm(rng):
    for w in _rotation_vectors(rng)[20:-1]:
        R = expm(w)
        np.testing.assert_allclose(R @ w, w, rtol=0, atol=1e-12)
        assert abs(_geodesic(np.eye(3), R) - np.linalg.norm(w)) < 1e-7


def test_reorthonormalize(rng):
    for _ in range(50):
        R = Rotation.random(random_state=rng).as_matrix()
        N = rng.uniform(-1e-6, 1e-6, size=(3, 3))
        Q = R + N
        Q1 = reorthonormalize(Q)
        err0 = np.abs(Q.T @ Q - np.eye(3)).max()
        err1 = np.abs(Q1.T @ Q1 - np.eye(3)).max()
        assert err1 < 1e-11, f"Q'Q - I after one step: {err1:.3e} (before: {err0:.3e})"
        assert err1 < 1e-3 * err0
        # exactly, Q1'Q1 - I = -3/4 E^2 + 1/4 E^3 with E = Q'Q - I: the error is squared
        E = Q.T @ Q - np.eye(3)
        E1 = Q1.T @ Q1 - np.eye(3)
        bound = 0.75 * np.linalg.norm(E, 2) ** 2 + 0.25 * np.linalg.norm(E, 2) ** 3 + 1e-15
        assert np.linalg.norm(E1, 2) <= bound
        assert np.linalg.det(Q1) > 0.0
        # Q1 is the nearest rotation (the polar factor) up to the Newton step's residual, so it
        # is no farther from Q than the rotation Q was perturbed from
        U, _ = scipy.linalg.polar(Q)
        np.testing.assert_allclose(Q1, U, rtol=0, atol=1e-11)
        dist = np.linalg.norm(Q1 - Q)
        assert dist <= np.linalg.norm(N) + 1e-12
        assert np.abs(Q1 - Q).max() < 2e-6


def test_reorthonormalize_keeps_rotation(rng):
    R = Rotation.random(random_state=rng).as_matrix()
    np.testing.assert_allclose(reorthonormalize(R), R, rtol=0, atol=1e-15)


def test_super_fibonacci_rotations():
    n = 1000
    Rs = super_fibonacci(n)
    assert Rs.shape == (n, 3, 3)
    eye = np.broadcast_to(np.eye(3), Rs.shape)
    np.testing.assert_allclose(np.swapaxes(Rs, 1, 2) @ Rs, eye, rtol=0, atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(Rs), 1.0, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(super_fibonacci(n), Rs)
    # no two samples coincide
    flat = Rs.reshape(n, 9)
    gram = flat @ flat.T  # = trace(R_i' R_j)
    np.fill_diagonal(gram, -np.inf)
    assert gram.max() < 3.0 - 1e-6


def test_super_fibonacci_covers_so3(rng):
    samples = super_fibonacci(4096).reshape(-1, 9)
    probes = Rotation.random(200, random_state=rng).as_matrix().reshape(-1, 9)
    tr = probes @ samples.T  # trace(R1' R2)
    nearest = np.arccos(np.clip((tr.max(axis=1) - 1.0) / 2.0, -1.0, 1.0))
    assert nearest.max() < 0.3, f"largest distance to the nearest sample: {nearest.max():.3f} rad"


def test_covering_check_can_fail(rng):
    # a sample confined to rotations about one axis must fail the same covering check
    angles = np.linspace(-np.pi, np.pi, 4096)
    samples = Rotation.from_rotvec(angles[:, None] * np.array([0.0, 0.0, 1.0])).as_matrix().reshape(-1, 9)
    probes = Rotation.random(200, random_state=rng).as_matrix().reshape(-1, 9)
    tr = probes @ samples.T
    nearest = np.arccos(np.clip((tr.max(axis=1) - 1.0) / 2.0, -1.0, 1.0))
    assert nearest.max() > 0.3


def test_quaternion_to_matrix_matches_scipy(rng):
    q = rng.normal(size=(100, 4))
    expected = Rotation.from_quat(q).as_matrix()  # scalar-last, normalises
    np.testing.assert_allclose(quaternion_to_matrix(q), expected, rtol=0, atol=1e-13)
    # single quaternion and the identity
    np.testing.assert_allclose(quaternion_to_matrix(q[0]), expected[0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(quaternion_to_matrix(np.array([0.0, 0.0, 0.0, 2.0])), np.eye(3), atol=0)
