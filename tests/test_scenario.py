"""Scenario files: every shipped scenario loads, and every schema key is documented."""

import re
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from snakectl.scenario import ScenarioSpec, load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))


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


def test_every_key_is_documented():
    doc = (ROOT / "scenarios" / "README.md").read_text()
    documented = set(re.findall(r"^\| `([^`]+)` \|", doc, flags=re.M))
    keys = set(leaf_keys(ScenarioSpec))
    assert keys - documented == set(), f"undocumented keys: {sorted(keys - documented)}"


def test_overrides_apply_and_are_validated(tmp_path):
    scen = load_scenario(SCENARIOS[0], {"control_rate_hz": 500.0, "controller.k_g": 2.0})
    assert scen.spec.control_rate_hz == 500.0 and scen.spec.controller.k_g == 2.0
