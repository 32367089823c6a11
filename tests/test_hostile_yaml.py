"""Hostile YAML structure: duplicate keys at any depth, nesting past the limit, self-referring
and exponentially expanding aliases, oversized files. Each is refused by ``validate`` and by
``run`` with exit 2 before anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from snakectl.io.loading import MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES

from hostile import assert_refused, base, cli, write


def _text(**raw: str) -> str:
    """The base as YAML, with each key of raw replaced by raw YAML text (written verbatim)."""
    data = base()
    for key in raw:
        data[key] = f"@{key}@"
    text = yaml.safe_dump(data, sort_keys=False, width=1 << 30)
    for key, value in raw.items():
        text = text.replace(f"'@{key}@'", value)
    return text


def _duplicate_top() -> str:
    return _text() + "duration: 0.25\n"


def _duplicate_nested() -> str:
    # a second k_g inside the controller mapping, after the file's own
    return _text().replace("controller:\n", "controller:\n  k_g: 5.0\n", 1)


def _duplicate_in_list_item() -> str:
    return _text().replace("- t0: 0.25\n", "- t0: 0.25\n    t0: 0.3\n", 1)


def _too_deep() -> str:
    return _text(description="[" * (MAX_DEPTH + 5) + "]" * (MAX_DEPTH + 5))


def _deep_python_limit() -> str:
    # far past Python's recursion limit: must not surface as a RecursionError
    return _text(description="[" * 5000 + "]" * 5000)


def _self_alias() -> str:
    return _text(seed="&loop [*loop]")


def _laughs() -> str:
    lines = ["a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]"]
    for i in range(1, 7):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return "x_laughs:\n" + "\n".join("  " + ln for ln in lines) + "\n" + _text()


def _oversized() -> str:
    return _text() + "# " + "x" * (MAX_FILE_BYTES + 10) + "\n"


CASES = [
    ("duplicate_top_key", _duplicate_top, ("duration", "line")),
    ("duplicate_nested_key", _duplicate_nested, ("controller.k_g", "line")),
    ("duplicate_key_in_table_row", _duplicate_in_list_item, ("reference.table[1].t0", "line")),
    ("nesting_past_limit", _too_deep, (str(MAX_DEPTH), "line")),
    ("nesting_past_python_recursion", _deep_python_limit, (str(MAX_DEPTH),)),
    ("self_referring_alias", _self_alias, ("seed", "alias")),
    ("alias_expansion_bomb", _laughs, (str(MAX_NODES),)),
    ("file_over_1_mib", _oversized, ("1 MiB",)),
]


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize(("make", "names"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_refused_with_file_key_and_line(make, names, command: str, tmp_path: Path):
    scen = write(tmp_path, make())
    out = tmp_path / "out"
    args = ("--out", str(out)) if command == "run" else ()
    proc = cli(tmp_path, command, str(scen), *args)
    assert_refused(proc, out, str(scen), *names)


def test_plain_aliases_still_load(tmp_path: Path):
    """Positive control: an ordinary alias (a row's v reused) is no duplicate and no bomb."""
    text = _text().replace("  g0:\n", "  g0: &origin\n", 1)
    text = text.replace("  g:\n  - 0.0\n  - 0.0\n  - 0.0\n", "  g: *origin\n", 1)
    assert "*origin" in text
    scen = write(tmp_path, text)
    proc = cli(tmp_path, "validate", str(scen))
    assert proc.returncode == 0, proc.stderr
    assert "valid" in proc.stdout
