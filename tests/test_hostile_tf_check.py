"""``tf-check`` arguments checked before anything is sampled: ``--n-theta``/``--n-rot`` positive
integers, ``--step`` finite and > 0, ``--threshold`` finite and >= 0, a ``--json`` path that can
be written, and the size of the sample (n_theta x n_rot per eta_r, times the distinct eta_r,
and the instants the reference is sampled at) within documented limits. Exit 2 with the
argument named and no certificate printed or written; a margin below the threshold exits 1."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from snakectl.cli import MAX_TF_EVALUATIONS, MAX_TF_GRID, MAX_TF_TIMES

from hostile import assert_refused, base, cli, write

SMALL = ("--n-theta", "4", "--n-rot", "16")

CASES = [
    # (id, arguments, names in the message)
    ("n_theta_zero", ("--n-theta", "0"), ("--n-theta", "positive integer")),
    ("n_rot_negative", ("--n-rot", "-3"), ("--n-rot", "positive integer")),
    ("n_theta_not_an_integer", ("--n-theta", "2.5"), ("--n-theta", "invalid int")),
    ("step_nan", ("--step", "nan"), ("--step", "finite")),
    ("step_inf", ("--step", "inf"), ("--step", "finite")),
    ("step_zero", ("--step", "0"), ("--step", "> 0")),
    ("threshold_negative", ("--threshold", "-1"), ("--threshold", ">= 0")),
    ("threshold_nan", ("--threshold", "nan"), ("--threshold", "finite")),
    ("json_in_missing_folder", ("--json", "no_such_folder/cert.json"), ("--json", "not an existing folder")),
    ("json_is_a_folder", ("--json", "."), ("--json", "is a folder")),
    (
        "grid_too_large",
        ("--n-theta", "10000", "--n-rot", "10000"),
        ("--n-theta x --n-rot", f"{MAX_TF_GRID:.0e}"),
    ),
    (
        "too_many_evaluations",
        ("--n-theta", "3000", "--n-rot", "3000", "--step", "0.01"),
        (f"{MAX_TF_EVALUATIONS:.0e}", "min"),
    ),
    ("step_too_fine", ("--step", "1e-9"), ("--step", f"{MAX_TF_TIMES:.0e}")),
]


@pytest.mark.parametrize(("args", "names"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_refused_before_sampling(args, names, tmp_path: Path):
    scen = write(tmp_path, base())
    written = tmp_path / "cert.json"
    extra = () if "--json" in args else ("--json", str(written))
    proc = cli(tmp_path, "tf-check", str(scen), *args, *extra)
    if "invalid int" in names:  # argparse's own refusal: exit 2 with its usage line
        assert proc.returncode == 2 and "Traceback" not in proc.stderr and names[0] in proc.stderr
    else:
        assert_refused(proc, None, *names)
    assert "transversality over" not in proc.stdout, proc.stdout
    assert not written.exists()


def test_sample_size_names_the_file(tmp_path: Path):
    scen = write(tmp_path, base())
    proc = cli(tmp_path, "tf-check", str(scen), "--n-theta", "3000", "--n-rot", "3000", "--step", "0.01")
    assert_refused(proc, None, str(scen), "distinct eta_r", "--n-theta")


def test_small_sample_holds_and_writes_json(tmp_path: Path):
    """Positive control: a small sample with threshold 0 holds (exit 0) and writes its JSON."""
    target = tmp_path / "cert.json"
    proc = cli(
        tmp_path, "tf-check", str(write(tmp_path, base())), *SMALL, "--threshold", "0", "--json", str(target)
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    cert = json.loads(target.read_text())
    assert cert["n_alpha"] == 64 and cert["threshold"] == 0.0
    assert all(e["sigma_min"] > 0.0 for e in cert["entries"])


def test_margin_below_threshold_exits_1(tmp_path: Path):
    """A threshold above every margin: the certificate does not hold, exit 1, JSON still written."""
    target = tmp_path / "cert.json"
    proc = cli(
        tmp_path, "tf-check", str(write(tmp_path, base())), *SMALL, "--threshold", "10", "--json", str(target)
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    assert "<-- below" in proc.stdout and "does NOT hold" in proc.stdout
    assert all(e["sigma_min"] < 10.0 for e in json.loads(target.read_text())["entries"])
