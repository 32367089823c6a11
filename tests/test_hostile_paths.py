"""Scenario names and output paths that would write outside the run folder, or could not be
written at all: refused with exit 2 naming the key (``name``, ``--out``) and the fix, before
anything runs and without creating any folder.

Every case runs the real CLI in its own folder (``cwd=tmp_path``), so that a name such as
``../../x`` would show up as a folder the test can see.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest
from hostile_cli import assert_bad_input, assert_consistent, assert_exit, cli, scenario, summary, tree

BAD_NAMES = {
    "parent_escape": "../../x",
    "absolute": "/tmp/snakectl_hostile_abs",
    "dot": ".",
    "dotdot": "..",
    "empty": "",
    "separator": "a/b",
    "backslash": "a\\b",
    "nul": "a\x00b",
    "newline": "a\nb",
    "escape_char": "a\x1bb",
    "too_long": "x" * 101,
    "too_many_bytes": "\u20ac" * 80,  # 80 characters, 240 bytes of UTF-8
    "leading_space": " lead",
}


def _fresh(tmp: Path) -> set[str]:
    return tree(tmp)


@pytest.mark.parametrize("bad", list(BAD_NAMES.values()), ids=list(BAD_NAMES))
@pytest.mark.parametrize("how", ["default_out", "batch_out"])
def test_unsafe_name_is_refused(bad: str, how: str, tmp_path: Path):
    """As ``runs/NAME`` (no --out) and as ``OUT/NAME`` in a batch of two."""
    path = scenario(tmp_path, name=bad, file="bad.yaml")
    before = _fresh(tmp_path)
    if how == "default_out":
        proc = cli(tmp_path, "run", str(path))
    else:
        good = scenario(tmp_path, name="good")
        before = _fresh(tmp_path)
        proc = cli(tmp_path, "run", str(good), str(path), "--out", "batch")
    assert_bad_input(proc, str(path), "key 'name'")
    assert _fresh(tmp_path) == before, "a folder or file was created"
    assert not Path("/tmp/snakectl_hostile_abs").exists()
    assert not (tmp_path.parent.parent / "x").exists()


def test_unsafe_name_by_override_is_refused(tmp_path: Path):
    path = scenario(tmp_path, name="fine")
    before = _fresh(tmp_path)
    proc = cli(tmp_path, "run", str(path), "--set", "name=../escape")
    assert_bad_input(proc, str(path), "key 'name'")
    assert _fresh(tmp_path) == before
    assert not (tmp_path.parent / "escape").exists()


def test_validate_refuses_an_unsafe_name(tmp_path: Path):
    path = scenario(tmp_path, name="../up", file="bad.yaml")
    proc = cli(tmp_path, "validate", str(path))
    assert_bad_input(proc, str(path), "key 'name'")


def test_empty_out_is_refused(tmp_path: Path):
    path = scenario(tmp_path, name="fine")
    before = _fresh(tmp_path)
    proc = cli(tmp_path, "run", str(path), "--out", "")
    assert_bad_input(proc, "--out")
    assert _fresh(tmp_path) == before


def test_out_name_too_long_is_refused(tmp_path: Path):
    """A folder name over the file system's 255-byte limit: the OS's ENAMETOOLONG, told as bad
    input naming the folder."""
    path = scenario(tmp_path, name="fine")
    before = _fresh(tmp_path)
    out = "o" * 300
    proc = cli(tmp_path, "run", str(path), "--out", out)
    assert_bad_input(proc, out)
    assert "too long" in proc.stderr.lower(), proc.stderr
    assert _fresh(tmp_path) == before


def test_a_safe_unusual_name_runs(tmp_path: Path):
    """Positive control: dots, dashes and non-ASCII letters within the limits are one folder."""
    name = "run.v1-\u00fcber_" + "x" * 80  # 93 characters, 94 bytes
    path = scenario(tmp_path, name=name, file="ok.yaml")
    proc = cli(tmp_path, "run", str(path))
    assert_exit(proc, 0)
    folder = tmp_path / "runs" / name
    s = assert_consistent(folder)
    assert s is not None and s["completed"] is True
    assert summary(folder)["scenario"] == name
    assert {p.split("/")[0] for p in tree(tmp_path)} == {"ok.yaml", "runs"}


def test_version_prints_the_package_version(tmp_path: Path):
    proc = cli(tmp_path, "--version")
    assert_exit(proc, 0)
    assert proc.stdout.strip() == f"snakectl {metadata.version('snakectl')}"
    assert tree(tmp_path) == set()
