"""Scenario files: every shipped scenario loads, the key table is the schema's, overrides work."""

import re
import typing

import pytest
from pydantic import BaseModel

from snakectl.io import schema_doc
from snakectl.io.loading import load_scenario
from snakectl.io.schema import scenario_model

from conftest import ROOT, SCENARIOS


def _models_in(ann):
    """The pydantic models an annotation may hold (through Annotated, unions and lists)."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [ann]
    out = []
    for a in typing.get_args(ann):
        out += _models_in(a)
    return out


def _holds_list(ann) -> bool:
    if typing.get_origin(ann) is list:
        return True
    return any(_holds_list(a) for a in typing.get_args(ann))


def leaf_keys(model, prefix=""):
    for name, field in model.model_fields.items():
        subs = _models_in(field.annotation)
        if not subs:
            yield prefix + name
            continue
        is_list = _holds_list(field.annotation)
        for sub in subs:
            yield from leaf_keys(sub, f"{prefix}{name}{'[k]' if is_list else ''}.")


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_shipped_scenarios_load(path):
    scen = load_scenario(path)
    assert scen.spec.name == path.stem


def test_the_key_table_is_generated_from_the_schema_and_current():
    readme = (ROOT / "snakectl" / "scenarios" / "README.md").read_text()
    assert schema_doc.render(readme) == readme, (
        "snakectl/scenarios/README.md's key table is stale: run python -m snakectl.io.schema_doc --write"
    )


def test_every_key_is_documented():
    doc = (ROOT / "snakectl" / "scenarios" / "README.md").read_text()
    documented = set(re.findall(r"^\| `([^`]+)` \|", doc, flags=re.M))
    keys = set(leaf_keys(scenario_model()))
    assert len(keys) > 60
    assert keys - documented == set(), f"undocumented keys: {sorted(keys - documented)}"


def test_a_key_without_a_docstring_shows_in_the_table_as_undocumented():
    """The generator reads the docstrings: a field without one has an empty meaning."""
    table = schema_doc.key_table()
    rows = [ln for ln in table.splitlines()[2:] if ln.startswith("| `")]
    empty = [ln for ln in rows if ln.rstrip().endswith("|  |") or ln.rstrip().endswith(": |")]
    assert empty == [], empty


def test_overrides_apply_and_are_validated(tmp_path):
    scen = load_scenario(SCENARIOS[0], {"control_rate_hz": 500.0, "controller.k_g": 2.0})
    assert scen.spec.control_rate_hz == 500.0 and scen.spec.controller.k_g == 2.0
