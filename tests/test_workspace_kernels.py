"""The ``*_to`` kernels write every entry of their output, whatever it held before.

The controller's kernels run on views of one uninitialised workspace, so a ``*_to`` form that
skipped an entry (a zero it assumed, a block it forgot) would read garbage. Each one is called
here on outputs filled with NaN and with large numbers, and must give, bit for bit, what its
allocating form gives (which the other test modules check against the mathematics).
"""

import numpy as np
import pytest

from snakectl.control.tf import transverse as tf
from snakectl.control.tf.spec import TFSpec
from snakectl.kinematics import snake
from snakectl.kinematics.error_system import flow_jacobians, flow_jacobians_to
from snakectl.lie import linalg, se2, so3

FILLS = (np.nan, 1e300)


def bits(x):
    return np.ascontiguousarray(x).view(np.uint64)


def same(a, b):
    return a.shape == b.shape and np.array_equal(bits(a), bits(b))


def rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@pytest.mark.parametrize("fill", FILLS)
def test_linalg(rng, fill):
    for n, k, m in ((3, 3, 3), (5, 5, 3), (3, 2, 4), (2, 4, 1)):
        A, B, x = rng.normal(size=(n, k)), rng.normal(size=(k, m)), rng.normal(size=k)
        A[0, 0] = 0.0  # the product skips zero entries: the skip must not leave out[0, :] unset
        assert same(linalg.mm_to(A, B, np.full((n, m), fill)), linalg.mm(A, B))
        assert same(linalg.mv_to(A, x, np.full(n, fill)), linalg.mv(A, x))
        assert same(linalg.mmt_to(A, np.full((n, n), fill)), linalg.mmt(A))
        np.testing.assert_allclose(linalg.mm(A, B), A @ B, rtol=1e-14, atol=1e-14)
    S = linalg.mmt(rng.normal(size=(3, 4)))
    b = rng.normal(size=3)
    assert same(linalg.solve_spd3_to(S, b, np.full(3, fill)), linalg.solve_spd3(S, b))
    assert np.isnan(linalg.solve_spd3_to(-S, b, np.zeros(3))).all()  # not positive definite


@pytest.mark.parametrize("fill", FILLS)
def test_group_laws(rng, fill):
    g1, g2 = rng.normal(size=3), rng.normal(size=3)
    assert same(se2.compose_to(g1, g2, np.full(3, fill)), se2.compose(g1, g2))
    assert same(se2.inverse_to(g1, np.full(3, fill)), se2.inverse(g1))
    assert same(se2.dL_to(g1, np.full((3, 3), fill)), se2.dL(g1))
    assert same(se2.dR_to(g2, g1, np.full((3, 3), fill)), se2.dR(g2, g1))
    w, Q = rng.normal(size=3), rotation(rng)
    scratch = lambda: np.full((3, 3), fill)  # noqa: E731
    assert same(so3.skew_to(w, scratch()), so3.skew(w))
    assert same(so3.expm_to(w, scratch(), scratch(), scratch()), so3.expm(w))
    assert same(so3.reorthonormalize_to(Q, scratch(), scratch(), scratch()), so3.reorthonormalize(Q))


@pytest.mark.parametrize("fill", FILLS)
def test_snake_matrices(rng, fill):
    phi, eta = rng.uniform(-2, 2, 2), rng.normal(size=2)
    assert same(snake.A_phi_to(phi, np.full((2, 2), fill)), snake.A_phi(phi))
    assert same(snake.A_eta_inv_to(eta, np.full((2, 2), fill)), snake.A_eta_inv(eta))
    assert same(snake.C_matrix_to(0.3, np.full((3, 2), fill)), snake.C_matrix(0.3))


@pytest.mark.parametrize("fill", FILLS)
def test_flows_and_transverse_function(rng, fill):
    prm = TFSpec().packed()
    eta_r = rng.normal(size=2)
    for _ in range(20):
        a, xi0 = rng.normal(size=5), rng.normal(size=5)
        outs = (np.full(5, fill), np.full((5, 5), fill), np.full((5, 5), fill), np.full((5, 2), fill))
        got = flow_jacobians_to(a, xi0, eta_r, 0.2, *outs)
        assert all(same(x, y) for x, y in zip(got, flow_jacobians(a, xi0, eta_r, 0.2), strict=True))
        th, Q = rng.uniform(-np.pi, np.pi), rotation(rng)
        got = tf.tau_to(th, prm, np.full(5, fill), np.full(5, fill))
        assert all(same(x, y) for x, y in zip(got, tf.tau(th, prm), strict=True))
        got = tf.nu_to(Q, prm, np.full(5, fill), np.full((5, 3), fill))
        assert all(same(x, y) for x, y in zip(got, tf.nu(Q, prm), strict=True))
        outs = (np.full(5, fill), np.full((5, 4), fill), np.full((5, 2), fill))
        got = tf.transverse_to(th, Q, eta_r, 0.2, prm, *outs, np.full(tf.N_TRANSVERSE_WORK, fill))
        assert all(same(x, y) for x, y in zip(got, tf.transverse(th, Q, eta_r, 0.2, prm), strict=True))


def test_transverse_workspace_is_the_size_it_declares(rng):
    """One entry short and the kernel refuses (a view of the wrong size cannot be reshaped)."""
    prm = TFSpec().packed()
    outs = (np.empty(5), np.empty((5, 4)), np.empty((5, 2)))
    with pytest.raises(ValueError):
        short = np.empty(tf.N_TRANSVERSE_WORK - 1)
        tf.transverse_to(0.1, np.eye(3), np.array([0.5, -0.5]), 0.2, prm, *outs, short)
