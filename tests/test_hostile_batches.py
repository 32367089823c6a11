"""Batches whose runs would share a folder, or write into one snakectl did not make: refused
with exit 2 naming both files, before anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest
from hostile_cli import assert_bad_input, assert_consistent, assert_exit, cli, listing, scenario, tree


@pytest.mark.parametrize("out", [None, "batch"], ids=["runs_NAME", "out_NAME"])
def test_two_files_with_one_name_are_refused(out: str | None, tmp_path: Path):
    a = scenario(tmp_path, name="same", file="a.yaml")
    b = scenario(tmp_path, name="same", file="b.yaml", duration=0.6)
    before = tree(tmp_path)
    args = ["run", str(a), str(b)] + (["--out", out] if out else [])
    proc = cli(tmp_path, *args)
    assert_bad_input(proc, str(a), str(b), "key 'name'", "'same'")
    assert tree(tmp_path) == before, "something was written"


def test_the_same_file_twice_is_refused(tmp_path: Path):
    a = scenario(tmp_path, name="twice")
    before = tree(tmp_path)
    proc = cli(tmp_path, "run", str(a), str(a), "--out", "batch")
    assert_bad_input(proc, str(a), "key 'name'")
    assert tree(tmp_path) == before


def test_one_name_given_to_both_by_set_is_refused(tmp_path: Path):
    a = scenario(tmp_path, name="first")
    b = scenario(tmp_path, name="second")
    before = tree(tmp_path)
    proc = cli(tmp_path, "check", str(a), str(b), "--out", "batch", "--set", "name=both")
    assert_bad_input(proc, str(a), str(b), "'both'")
    assert tree(tmp_path) == before


def test_a_foreign_second_folder_stops_the_batch_before_it_runs(tmp_path: Path):
    """The second run's folder holds a file snakectl did not write: nothing runs, nothing is
    touched."""
    a = scenario(tmp_path, name="first")
    b = scenario(tmp_path, name="second")
    mine = tmp_path / "batch" / "second" / "thesis.tex"
    mine.parent.mkdir(parents=True)
    mine.write_text("mine\n")
    before = tree(tmp_path)
    proc = cli(tmp_path, "run", str(a), str(b), "--out", "batch")
    assert_bad_input(proc, "batch/second", "thesis.tex")
    assert tree(tmp_path) == before
    assert mine.read_text() == "mine\n"


def test_distinct_names_each_get_their_folder(tmp_path: Path):
    """Positive control: two names, two folders, each a complete result."""
    a = scenario(tmp_path, name="first")
    b = scenario(tmp_path, name="second")
    proc = cli(tmp_path, "run", str(a), str(b), "--out", "batch")
    assert_exit(proc, 0)
    assert listing(tmp_path / "batch") == {"first", "second"}
    for name in ("first", "second"):
        s = assert_consistent(tmp_path / "batch" / name)
        assert s is not None and s["completed"] is True and s["scenario"] == name
