"""The transversality certificate: H of Theorem 1's proof, both margins, their sampling."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from snakectl.control.tf.certificate import certify, h_matrix, margins, margins_along
from snakectl.control.tf.spec import TFSpec
from snakectl.control.tf.transverse import transverse
from snakectl.kinematics.error_system import fields
from snakectl.kinematics.snake import A_eta_inv, C_matrix
from snakectl.lie.se2 import X
from snakectl.lie.so3 import expm

GAMMA = math.pi / 3
PAPER = TFSpec()
ROOT = Path(__file__).resolve().parents[1]
NOMINAL = np.array([math.sqrt(3), -math.sqrt(3)])
#: eta_r at t = 13 s of the paper's reference (the largest turn rate of the scenario)
TURN = np.array([3.0293, -0.4348])


def test_h_is_the_fields_at_f_beside_the_tf_derivative(rng):
    for _ in range(10):
        th, Q = rng.uniform(-np.pi, np.pi), expm(rng.normal(size=3))
        eta_r = rng.uniform(-2, 2, 2)
        H, f = h_matrix(th, Q, eta_r, GAMMA, PAPER.packed())
        f2, dfY, _ = transverse(th, Q, eta_r, GAMMA, PAPER.packed())
        np.testing.assert_array_equal(f, f2)
        np.testing.assert_allclose(H[:, :2], fields(f, eta_r, GAMMA)[:, :2], atol=1e-15)
        np.testing.assert_allclose(H[:, 2:], dfY, atol=1e-15)


def test_margins_are_the_smallest_singular_value_and_the_condition_2_gap(rng):
    for _ in range(20):
        th, Q = rng.uniform(-np.pi, np.pi), expm(rng.normal(size=3))
        eta_r = rng.uniform(-2, 2, 2)
        H, f = h_matrix(th, Q, eta_r, GAMMA, PAPER.packed())
        sig, gap = margins(th, Q, eta_r, GAMMA, PAPER.packed())
        np.testing.assert_allclose(sig, np.linalg.svd(H, compute_uv=False)[-1], atol=1e-9)
        assert gap == abs(eta_r[0] + f[3] - eta_r[1] - f[4])


def test_rank_of_h_is_two_plus_rank_of_h_g(rng):
    """(29)-(30): with A(eta_r + f_eta) invertible, rank H = 5 iff rank H_g = 3; the smallest
    singular values of H and H_g vanish together."""
    prm = PAPER.packed()
    pairs = []
    for _ in range(300):
        th, Q = rng.uniform(-np.pi, np.pi), expm(rng.normal(size=3) * 2)
        H, f = h_matrix(th, Q, TURN, GAMMA, prm)
        _, dfY, _ = transverse(th, Q, TURN, GAMMA, prm)
        Hg = X(f[:3]) @ C_matrix(GAMMA) @ A_eta_inv(TURN + f[3:]) @ dfY[3:] - dfY[:3]
        pairs.append((np.linalg.svd(H, compute_uv=False)[-1], np.linalg.svd(Hg, compute_uv=False)[-1]))
    s_h, s_g = np.array(pairs).T
    # the worst samples of one are among the worst of the other
    worst_h = set(np.argsort(s_h)[:15])
    worst_g = set(np.argsort(s_g)[:30])
    assert len(worst_h & worst_g) >= 10


def test_margins_along_a_trajectory_match_pointwise_margins(rng):
    n = 25
    alpha = np.empty((n, 10))
    for k in range(n):
        alpha[k, 0] = rng.uniform(-np.pi, np.pi)
        alpha[k, 1:] = expm(rng.normal(size=3)).ravel()
    eta_r = NOMINAL + rng.uniform(-0.5, 0.5, (n, 2))
    sig, gap = margins_along(alpha, eta_r, GAMMA, PAPER.packed())
    for k in range(n):
        s, g = margins(alpha[k, 0], alpha[k, 1:].reshape(3, 3).copy(), eta_r[k].copy(), GAMMA, PAPER.packed())
        assert (sig[k], gap[k]) == (s, g)


def test_paper_parameters_give_a_margin_per_eta_r_not_a_yes():
    """With eps = 1 the printed function is transverse on the whole sample at the nominal
    eta_r but not at the eta_r of the turn (t = 13 s): the certificate must tell them apart."""
    cert = certify(PAPER, GAMMA, [NOMINAL, TURN], n_theta=32, n_rot=1024)
    nominal, turn = cert.entries
    assert nominal.fraction_below == 0.0 and nominal.sigma_min > 5 * cert.threshold
    assert turn.fraction_below > 0.0 and turn.sigma_min < cert.threshold
    assert not cert.holds
    again = certify(PAPER, GAMMA, [NOMINAL, TURN], n_theta=32, n_rot=1024)
    assert again == cert  # deterministic


def test_tf_check_command_reports_each_eta_r(tmp_path):
    out = tmp_path / "cert.json"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakectl.cli",
            "tf-check",
            str(ROOT / "snakectl" / "scenarios" / "paper_section5.yaml"),
            "--n-theta",
            "8",
            "--n-rot",
            "64",
            "--step",
            "2.0",
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode in (0, 1), res.stderr
    assert "Traceback" not in res.stderr
    assert "min sigma(H)" in res.stdout
    import json

    data = json.loads(out.read_text())
    assert data["n_alpha"] == 8 * 64
    assert len(data["entries"]) >= 3
    assert all("sigma_min" in e and "gap_min" in e and "first_t" in e for e in data["entries"])
