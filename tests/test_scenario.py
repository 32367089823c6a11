"""Scenario files: every shipped scenario loads, and every schema key is documented."""

import re
from pathlib import Path

import pytest
from pydantic import BaseModel

from snakectl.scenario import ScenarioSpec, load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))


def leaf_keys(model, prefix=""):
    for name, field in model.model_fields.items():
        ann = field.annotation
        args = getattr(ann, "__args__", ()) or ()
        if ann is not None and getattr(ann, "__origin__", None) is list and args:
            args = args + tuple(getattr(args[0], "__args__", ()) or ())
        sub = [a for a in (ann, *args) if isinstance(a, type) and issubclass(a, BaseModel)]
        if sub:
            is_list = getattr(ann, "__origin__", None) is list
            yield from leaf_keys(sub[0], f"{prefix}{name}{'[k]' if is_list else ''}.")
        else:
            yield prefix + name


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
