"""The key table of ``snakectl/scenarios/README.md``, generated from the scenario schema.

Every row comes from a field of a settings model: its dotted key, its default, the range its
constraints allow, and its docstring; the component keys (``plant``, ``controller``,
``reference.generator``) list the registered types and, per type, the keys it adds. The table
sits between two markers in the README; ``tests/test_scenario.py`` fails when it is stale.

Usage: ``python -m snakectl.io.schema_doc [--write | --check] [README]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import typing
from pathlib import Path

import annotated_types as at
from pydantic import BaseModel

from snakectl.core import registry
from snakectl.io.schema import UNION_PATHS, models_in, scenario_model


def marker(module: str) -> str:
    """The opening marker of a key table that ``python -m MODULE --write`` regenerates."""
    return f"<!-- keys: generated from the schema by `python -m {module} --write`; do not edit -->"


BEGIN = marker("snakectl.io.schema_doc")
END = "<!-- end of keys -->"
README = Path(__file__).resolve().parents[1] / "scenarios" / "README.md"


def _default(info) -> str:
    if info.is_required():
        return "required"
    value = info.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        return ""
    if value is None:
        return "`null`"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f"`{value}`" if value else '`""`'
    return f"`{json.dumps(value)}`"


def _constraints(ann) -> list:
    """The annotated-types constraints anywhere inside an annotation."""
    out = []
    for m in getattr(ann, "__metadata__", ()):
        out += [m, *getattr(m, "metadata", [])]  # a pydantic Field() carries its constraints
    for a in typing.get_args(ann):
        if not isinstance(a, str):
            out += _constraints(a)
    return out


def _range(info) -> str:
    parts = []
    metadata = [*info.metadata, *_constraints(info.annotation)]
    for m in metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if isinstance(m, getattr(at, attr.capitalize())):
                parts.append(f"{sym} {getattr(m, attr):g}")
    lo = next((m.min_length for m in metadata if isinstance(m, at.MinLen)), None)
    hi = next((m.max_length for m in metadata if isinstance(m, at.MaxLen)), None)
    if lo is not None and lo == hi:
        parts.append(f"{lo} numbers")
    elif lo is not None:
        parts.append("non-empty")
    literals = [a for a in _args(info.annotation) if isinstance(a, str)]
    if literals:
        parts.append(", ".join(f"`{v}`" for v in literals))
    if type(None) in _plain(info.annotation):
        parts.append("`null`")
    return "; ".join(dict.fromkeys(parts))  # a bound shared by a number and a list of them once


def _plain(ann) -> list:
    if isinstance(ann, type):
        return [ann]
    out = []
    for a in typing.get_args(ann):
        out += _plain(a)
    return out


def _args(ann):
    if typing.get_origin(ann) is typing.Literal:
        return list(typing.get_args(ann))
    out = []
    for a in typing.get_args(ann):
        out += _args(a)
    return out


def _meaning(info) -> str:
    return " ".join((info.description or "").split()).replace("``", "`")


def _is_list(ann) -> bool:
    if typing.get_origin(ann) is list:
        return True
    return any(_is_list(a) for a in typing.get_args(ann))


def _is_dict(ann) -> bool:
    if typing.get_origin(ann) is dict:
        return True
    return any(_is_dict(a) for a in typing.get_args(ann))


def _rows(model, prefix: str, path: tuple) -> list[tuple[str, str, str, str]]:
    rows = []
    for name, info in model.model_fields.items():
        key = prefix + name
        sub_path = (*path, name)
        kind = UNION_PATHS.get(sub_path)
        if kind is not None:
            rows += _component_rows(kind, key + ".", info)
            continue
        subs = models_in(info.annotation)
        if not subs:
            rows.append((key, _default(info), _range(info), _meaning(info)))
            continue
        if _is_list(info.annotation) or _is_dict(info.annotation):
            rows.append((key, _default(info), _range(info), _meaning(info)))
            inner = key + ("[k]." if _is_list(info.annotation) else ".KEY.")
        else:
            inner = key + "."
        if len(subs) == 1:
            rows += _rows(subs[0], inner, sub_path)
            continue
        # a union of models (the distributions of a random key): one row per key, saying which
        # alternatives have it and where they differ
        per_key: dict[str, list] = {}
        for sub in subs:
            for row in _rows(sub, inner, sub_path):
                per_key.setdefault(row[0], []).append((_tag(sub), *row[1:]))
        for k, alts in per_key.items():
            _, dflt, rng, meaning = alts[0]
            if len(alts) > 1 and all(r == f"`{t}`" for t, _, r, _ in alts):  # the tag itself
                rows.append(
                    (k, dflt, ", ".join(r for _, _, r, _ in alts), "Which alternative: each has its keys.")
                )
                continue
            if any(r != rng for _, _, r, _ in alts):
                rng = "; ".join(f"`{t}`: {r or 'any'}" for t, _, r, _ in alts)
            if len(alts) < len(subs):
                meaning = ", ".join(f"`{t}`" for t, *_ in alts) + ": " + meaning
            rows.append((k, dflt, rng, meaning))
    return rows


def _tag(model) -> str:
    """The name an alternative of a union goes by: its one-valued Literal field (``dist``)."""
    for info in model.model_fields.values():
        args = typing.get_args(info.annotation)
        if typing.get_origin(info.annotation) is typing.Literal and len(args) == 1:
            return str(args[0])
    return model.__name__


def _component_rows(kind: str, prefix: str, info) -> list[tuple[str, str, str, str]]:
    entries = registry.components(kind)
    default = info.get_default()
    dtype = getattr(default, "type", None)
    types = "; ".join(f"`{e.type}`: {e.summary.rstrip('.')}" for e in entries)
    allowed = ", ".join(f"`{e.type}`" for e in entries)
    rows = [(prefix + "type", f"`{dtype}`" if dtype else "required", allowed, f"{_meaning(info)} {types}.")]
    merged: dict[str, list] = {}
    for e in entries:
        for key, dflt, rng, meaning in _rows(e.spec, prefix, ()):
            if key == prefix + "type":
                continue
            merged.setdefault(key, []).append((e.type, dflt, rng, meaning))
    for key, per_type in merged.items():
        _, dflt, rng, meaning = per_type[0]
        if any(m != meaning for *_, m in per_type):
            meaning = "; ".join(f"`{t}`: {m.rstrip('.')}" for t, _, _, m in per_type) + "."
        elif len(per_type) < len(entries):
            meaning = ", ".join(f"`{t}`" for t, *_ in per_type) + ": " + meaning
        if any((d, r) != (dflt, rng) for _, d, r, _ in per_type):
            dflt = "; ".join(f"`{t}`: {d}" for t, d, _, _ in per_type)
            rng = "; ".join(f"`{t}`: {r}" for t, _, r, _ in per_type)
        rows.append((key, dflt, rng, meaning))
    return rows


def key_table(model=None) -> str:
    """The markdown table of every key of a settings model (default: the scenario's).

    Parameters
    ----------
    model : type of pydantic.BaseModel, optional
        The model whose fields, nested models included, are the rows.

    Returns
    -------
    str
    """
    lines = ["| key | default | allowed | meaning |", "| --- | --- | --- | --- |"]
    for key, dflt, rng, meaning in _rows(scenario_model() if model is None else model, "", ()):
        lines.append(f"| `{key}` | {dflt} | {rng} | {meaning} |")
    return "\n".join(lines)


def render(readme_text: str, table: str | None = None, begin: str = BEGIN) -> str:
    """The README with its key table (between ``begin`` and :data:`END`) replaced by ``table``
    (default: the scenario's, generated now)."""
    head, sep, rest = readme_text.partition(begin)
    if not sep or END not in rest:
        raise ValueError(f"the README has no {begin!r} ... {END!r} section")
    _, _, tail = rest.partition(END)
    return f"{head}{begin}\n{key_table() if table is None else table}\n{END}{tail}"


def main(
    argv=None, readme: Path = README, table=key_table, begin: str = BEGIN, what: str = "scenario"
) -> int:
    """``python -m snakectl.io.schema_doc [--write | --check] [README]``: print, rewrite or check
    the key table of a README (the study's: :mod:`snakectl.study.schema_doc`)."""
    ap = argparse.ArgumentParser(description=f"the {what} key table, generated from the schema")
    ap.add_argument("readme", nargs="?", default=str(readme))
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--write", action="store_true", help="rewrite the table in the README")
    group.add_argument("--check", action="store_true", help="exit 1 if the README's table is stale")
    args = ap.parse_args(argv)
    if not (args.write or args.check):
        print(table())
        return 0
    path = Path(args.readme)
    text = path.read_text(encoding="utf-8")
    new = render(text, table(), begin)
    if args.write:
        path.write_text(new, encoding="utf-8")
        return 0
    return 0 if new == text else 1


if __name__ == "__main__":
    sys.exit(main())
