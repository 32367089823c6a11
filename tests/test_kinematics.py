"""Unit tests for snakectl.kinematics: eqs (9)-(15) and the non-slip constraints they encode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from snakectl.kinematics.snake import (
    A_eta,
    A_eta_inv,
    A_phi,
    C_matrix,
    body_velocity,
    det_A_phi,
    eta_to_phi,
    g_rate,
    nominal_stance,
    phi_rate,
    phi_to_eta,
    segment_poses,
)
from snakectl.lie.se2 import X

from conftest import random_shapes

GAMMA = math.pi / 3
N_SAMPLES = 50
FD_H = 1e-6


def _phis(rng, n=N_SAMPLES, margin=0.1):
    return random_shapes(rng, n, margin)


def _poses(rng, n=N_SAMPLES):
    g = np.empty((n, 3))
    g[:, :2] = rng.uniform(-5.0, 5.0, size=(n, 2))
    g[:, 2] = rng.uniform(-2 * math.pi, 2 * math.pi, size=n)
    return g


# --------------------------------------------------------------------------- the matrices


def test_A_phi_entries(rng):
    for p in _phis(rng):
        expected = np.array(
            [[math.sin(p[0]), -1.0 - math.cos(p[0])], [-math.sin(p[1]), 1.0 + math.cos(p[1])]]
        )
        np.testing.assert_allclose(A_phi(p), expected, rtol=0, atol=1e-15)


def test_det_A_phi(rng):
    for p in _phis(rng, margin=0.0):
        d = det_A_phi(p)
        np.testing.assert_allclose(d, np.linalg.det(A_phi(p)), rtol=0, atol=1e-13)
        np.testing.assert_allclose(
            d, math.sin(p[0]) - math.sin(p[1]) + math.sin(p[0] - p[1]), rtol=0, atol=1e-13
        )


@pytest.mark.parametrize("phi", [(0.4, 0.4), (math.pi, 0.3), (-0.2, math.pi), (-math.pi, -1.0)])
def test_det_A_phi_vanishes_at_singular_shapes(phi):
    assert abs(det_A_phi(np.array(phi))) < 1e-15


def test_A_eta_and_inverse(rng):
    for p in _phis(rng):
        eta = phi_to_eta(p)
        A = A_eta(eta)
        np.testing.assert_allclose(A, [[eta[0], -1.0], [-eta[1], 1.0]], rtol=0, atol=0)
        Ai = A_eta_inv(eta)
        np.testing.assert_allclose(Ai @ A, np.eye(2), rtol=0, atol=1e-12 * (1 + np.abs(eta).max()))
        np.testing.assert_allclose(A @ Ai, np.eye(2), rtol=0, atol=1e-12 * (1 + np.abs(eta).max()))
        np.testing.assert_allclose(Ai, np.linalg.inv(A), rtol=1e-12, atol=1e-12)


def test_C_matrix(rng):
    for gamma in [0.0, GAMMA, -0.7, 1.2]:
        C = C_matrix(gamma)
        np.testing.assert_allclose(
            C, [[math.cos(gamma), 0.0], [-math.sin(gamma), 0.0], [0.0, 1.0]], rtol=0, atol=0
        )
    for g in _poses(rng):
        v = rng.uniform(-2.0, 2.0, size=2)
        # eq (15) and eq (9) are the same pose rate
        np.testing.assert_allclose(X(g) @ C_matrix(GAMMA) @ v, g_rate(g, v, GAMMA), rtol=0, atol=1e-14)


def test_phi_eta_round_trip(rng):
    for p in _phis(rng, margin=1e-3):
        eta = phi_to_eta(p)
        np.testing.assert_allclose(eta, np.tan(p / 2), rtol=1e-15, atol=0)
        np.testing.assert_allclose(eta_to_phi(eta), p, rtol=0, atol=1e-14)
    eta = rng.uniform(-50.0, 50.0, size=(N_SAMPLES, 2))
    for e in eta:
        p = eta_to_phi(e)
        assert np.all(np.abs(p) < math.pi)
        np.testing.assert_allclose(phi_to_eta(p), e, rtol=1e-12, atol=0)


def test_eq10_and_eq13_consistent(rng):
    """d/dt tan(phi/2) under phi_dot = A_phi(phi) v equals A_eta(tan(phi/2)) v."""
    for p in _phis(rng):
        v = rng.uniform(-2.0, 2.0, size=2)
        phi_dot = A_phi(p) @ v
        fd = (phi_to_eta(p + FD_H * phi_dot) - phi_to_eta(p - FD_H * phi_dot)) / (2 * FD_H)
        expected = A_eta(phi_to_eta(p)) @ v
        np.testing.assert_allclose(fd, expected, rtol=1e-7, atol=1e-7)
        # and exactly, by the chain rule
        chain = 0.5 * (1.0 + phi_to_eta(p) ** 2) * phi_dot
        np.testing.assert_allclose(chain, expected, rtol=1e-12, atol=1e-12)


def test_body_velocity_inverts_phi_rate(rng):
    for p in _phis(rng):
        v = rng.uniform(-2.0, 2.0, size=2)
        pd = phi_rate(p, v)
        np.testing.assert_allclose(pd, A_phi(p) @ v, rtol=0, atol=1e-15)
        scale = 1.0 / abs(det_A_phi(p))
        np.testing.assert_allclose(body_velocity(p, pd), v, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(
            body_velocity(p, pd), np.linalg.solve(A_phi(p), pd), rtol=0, atol=1e-13 * scale
        )


# --------------------------------------------------------------------------- non-slip constraints


def _axle_slip(g, phi, g_dot, phi_dot, gamma):
    """Lateral velocity of the three axle centres (mid, head, tail) by central differences."""
    plus = segment_poses(g + FD_H * g_dot, phi + FD_H * phi_dot, gamma)
    minus = segment_poses(g - FD_H * g_dot, phi - FD_H * phi_dot, gamma)
    here = segment_poses(g, phi, gamma)
    slip = []
    for axle, heading in [
        ("p_c", here.heading_mid),
        ("head_axle", here.heading_head),
        ("tail_axle", here.heading_tail),
    ]:
        vel = (getattr(plus, axle) - getattr(minus, axle)) / (2 * FD_H)
        normal = np.array([-math.sin(heading), math.cos(heading)])
        slip.append(float(vel @ normal))
    return np.array(slip)


def test_non_slip_constraints_hold(rng):
    for g, p in zip(_poses(rng), _phis(rng), strict=True):
        v = rng.uniform(-2.0, 2.0, size=2)
        slip = _axle_slip(g, p, g_rate(g, v, GAMMA), A_phi(p) @ v, GAMMA)
        assert np.abs(slip).max() < 1e-7, f"lateral axle velocities {slip} at phi={p}, v={v}"


def test_non_slip_constraints_detect_a_wrong_shape_rate(rng):
    for g, p in zip(_poses(rng), _phis(rng), strict=True):
        v = rng.uniform(-2.0, 2.0, size=2)
        phi_dot = rng.uniform(-2.0, 2.0, size=2)
        if np.linalg.norm(phi_dot - A_phi(p) @ v) < 0.1:
            continue
        slip = _axle_slip(g, p, g_rate(g, v, GAMMA), phi_dot, GAMMA)
        assert np.abs(slip).max() > 1e-3
        # the mid axle never slips: its motion comes from g alone
        assert abs(slip[0]) < 1e-7


def test_non_slip_constraints_detect_a_wrong_pose_rate(rng):
    # moving R_c along its own x axis (instead of the mid-segment heading) makes the mid axle slip
    for g, p in zip(_poses(rng), _phis(rng), strict=True):
        v = rng.uniform(0.5, 2.0, size=2)
        slip = _axle_slip(g, p, g_rate(g, v, 0.0), A_phi(p) @ v, GAMMA)
        assert abs(slip[0]) > 1e-3


# --------------------------------------------------------------------------- geometry


def test_nominal_stance_axles_on_rc_x_axis(rng):
    for gamma in [GAMMA, 0.2, -0.5]:
        phi = nominal_stance(gamma)
        np.testing.assert_array_equal(phi, [2 * gamma, -2 * gamma])
        for g in _poses(rng, 10):
            sp = segment_poses(g, phi, gamma)
            axis = np.array([math.cos(g[2]), math.sin(g[2])])
            for axle in (sp.head_axle, sp.tail_axle):
                d = axle - sp.p_c
                assert abs(d[0] * axis[1] - d[1] * axis[0]) < 1e-12  # parallel
                assert abs(np.linalg.norm(d) - 2 * math.cos(gamma)) < 1e-12
            # head ahead along +x of R_c, tail behind
            assert (sp.head_axle - sp.p_c) @ axis > 0
            assert (sp.tail_axle - sp.p_c) @ axis < 0


def test_off_nominal_axles_not_on_axis(rng):
    sp = segment_poses(np.zeros(3), nominal_stance(GAMMA) + np.array([0.3, 0.0]), GAMMA)
    assert abs(sp.head_axle[1]) > 1e-2


def test_headings_and_lengths(rng):
    for g, p in zip(_poses(rng), _phis(rng, margin=0.0), strict=True):
        sp = segment_poses(g, p, GAMMA)
        np.testing.assert_array_equal(sp.p_c, g[:2])
        assert abs(sp.heading_mid - (g[2] - GAMMA)) < 1e-15
        assert abs(sp.heading_head - sp.heading_mid - p[0]) < 1e-14
        assert abs(sp.heading_mid - sp.heading_tail - p[1]) < 1e-14
        for joint in (sp.joint1, sp.joint2):
            assert abs(np.linalg.norm(joint - sp.p_c) - 1.0) < 1e-14
        assert abs(np.linalg.norm(sp.head_axle - sp.joint1) - 1.0) < 1e-14
        assert abs(np.linalg.norm(sp.tail_axle - sp.joint2) - 1.0) < 1e-14
        # p_c is midway between the joints, on the mid-segment's axis
        np.testing.assert_allclose(0.5 * (sp.joint1 + sp.joint2), sp.p_c, rtol=0, atol=1e-14)
        m = np.array([math.cos(sp.heading_mid), math.sin(sp.heading_mid)])
        np.testing.assert_allclose(sp.joint1 - sp.p_c, m, rtol=0, atol=1e-14)
        # each outer segment points along its own heading from its joint
        h = np.array([math.cos(sp.heading_head), math.sin(sp.heading_head)])
        np.testing.assert_allclose(sp.head_axle - sp.joint1, h, rtol=0, atol=1e-14)
        t = np.array([math.cos(sp.heading_tail), math.sin(sp.heading_tail)])
        np.testing.assert_allclose(sp.joint2 - sp.tail_axle, t, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(sp.axles, np.stack([sp.tail_axle, sp.p_c, sp.head_axle]))
        assert sp.polyline().shape == (5, 2)
