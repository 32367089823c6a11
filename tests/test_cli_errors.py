"""Bad input on the command line: exit 2, one paragraph naming the file, the key and a fix.

Every malformed scenario is built in ``tmp_path`` from ``snakectl/scenarios/paper_section5.yaml``
(shortened to 0.5 s so that the one valid run stays quick) and run as
``snakectl run FILE --out DIR`` through ``snakectl.cli.main`` in this process
(:func:`hostile.cli`: the exit status, stdout and stderr a subprocess would give). Validation
failures exit before any simulation, so only the positive control pays the Numba compile.
"""

from __future__ import annotations

import copy
import json
import math
import re
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

from snakectl.io.errors import ScenarioError
from snakectl.io.loading import load_scenario

import hostile

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "snakectl" / "scenarios" / "paper_section5.yaml"
EXIT_BAD_INPUT = 2


def base_scenario() -> dict:
    """The paper's scenario, shortened to 0.5 s with a two-row table that covers it."""
    return hostile.base("cli_errors_base")


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def mutated(fn: Callable[[dict], object]) -> Callable[[Path], Path]:
    """A builder that applies ``fn`` to a copy of the base (``fn`` may return a replacement)."""

    def build(tmp: Path) -> Path:
        data = copy.deepcopy(base_scenario())
        out = fn(data)
        return write_yaml(tmp / "scenario.yaml", data if out is None else out)

    return build


def raw(text: str | bytes) -> Callable[[Path], Path]:
    def build(tmp: Path) -> Path:
        p = tmp / "scenario.yaml"
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text, encoding="utf-8")
        return p

    return build


def base_file(tmp: Path) -> Path:
    return write_yaml(tmp / "scenario.yaml", base_scenario())


def missing_file(tmp: Path) -> Path:
    return tmp / "no_such_scenario.yaml"


def directory(tmp: Path) -> Path:
    d = tmp / "a_directory.yaml"
    d.mkdir()
    return d


def _set(path: str, value):
    """Mutation: set a dotted key (``controller.tf.eps``) in the scenario dict."""

    def fn(data: dict) -> None:
        keys = path.split(".")
        node = data
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value

    return fn


def _rename_duration(data: dict) -> None:
    data["durration"] = data.pop("duration")


def _add_durration(data: dict) -> None:
    data["durration"] = 0.5


def _add_kg(data: dict) -> None:
    data["controller"]["kg"] = 2.0


def _gap(data: dict) -> None:
    data["reference"]["table"][1]["t0"] = 0.3


def _t1_not_after_t0(data: dict) -> None:
    data["reference"]["table"][1]["t1"] = 0.25


def _table_too_short(data: dict) -> None:
    data["reference"]["table"][1]["t1"] = 0.4


def _v_two_components(data: dict) -> None:
    data["reference"]["table"][0]["v"] = [0.0, 0.0]


def _no_reference(data: dict) -> None:
    del data["reference"]


def _empty_table(data: dict) -> None:
    data["reference"]["table"] = []


def _too_many_samples(data: dict) -> None:
    data["duration"] = 1000.0
    data["control_rate_hz"] = 100000.0
    data["reference"]["table"][1]["t1"] = 1000.0


YAML_UNBALANCED = """\
name: broken
duration: 0.5
reference:
  table:
    - {t0: 0.0, t1: 0.5, v: [0.0, 0.0, 0.0}
"""


@dataclass(frozen=True)
class Case:
    id: str
    build: Callable[[Path], Path]
    key: str | None
    """Dotted key the message must name (None: the problem is the whole file)."""
    expect: tuple[str, ...] = ()
    """Further substrings the message must contain (what is wrong)."""
    args: tuple[str, ...] = ()
    """Extra command-line arguments after ``--out DIR``."""
    names_file: bool = True
    patterns: tuple[str, ...] = field(default=())
    """Regular expressions the message must match."""


CASES = [
    Case("missing_file", missing_file, None, ("does not exist",)),
    Case("directory_not_file", directory, None, ("not a file",)),
    Case("yaml_unbalanced_bracket", raw(YAML_UNBALANCED), None, ("YAML",), patterns=(r"line \d+",)),
    Case("not_utf8", raw(b"name: \xff\xfe bad\nduration: 0.5\n"), None, ("cannot be read",)),
    Case("empty_file", raw(""), None, ("empty",)),
    Case("comments_only_file", raw("# nothing here\n\n"), None, ("empty",)),
    Case("top_level_list", raw("- name: a\n- duration: 0.5\n"), None, ("not a mapping",)),
    Case("top_level_scalar", raw("just a string\n"), None, ("not a mapping",)),
    Case("unknown_top_key_typo_durration", mutated(_rename_duration), "durration"),
    Case("unknown_top_key_alongside_duration", mutated(_add_durration), "durration", ("not part of",)),
    Case("unknown_nested_key_controller_kg", mutated(_add_kg), "controller.kg", ("not part of",)),
    Case("wrong_type_k_g", mutated(_set("controller.k_g", "fast")), "controller.k_g", ("fast",)),
    Case("out_of_range_k_eta", mutated(_set("controller.k_eta", -1)), "controller.k_eta", ("-1",)),
    Case("negative_duration", mutated(_set("duration", -1.0)), "duration", ("-1",)),
    Case("nan_duration", mutated(_set("duration", float("nan"))), "duration"),
    Case("bad_control_mode", mutated(_set("control_mode", "discrete")), "control_mode", ("discrete",)),
    Case("zero_control_rate", mutated(_set("control_rate_hz", 0)), "control_rate_hz"),
    Case("gamma_above_pi_2", mutated(_set("controller.gamma", 2.0)), "controller.gamma"),
    Case("gamma_zero", mutated(_set("controller.gamma", 0.0)), "controller.gamma"),
    Case("singular_phi_equal", mutated(_set("initial.phi", [1.0, 1.0])), "initial.phi", ("singular",)),
    Case("phi1_at_pi", mutated(_set("initial.phi", [math.pi, -1.0])), "initial.phi", ("singular",)),
    Case("phi_bad_literal", mutated(_set("initial.phi", "nominl")), "initial.phi"),
    Case("table_gap", mutated(_gap), "reference.table", ("row 1",)),
    Case("table_row_t1_not_after_t0", mutated(_t1_not_after_t0), "reference.table[1]", ("t1",)),
    Case("table_ends_before_duration", mutated(_table_too_short), "reference.table", ("0.4",)),
    Case("table_empty", mutated(_empty_table), "reference.table"),
    Case("v_two_components", mutated(_v_two_components), "reference.table[0].v"),
    Case("tf_eps_zero", mutated(_set("controller.tf.eps", 0.0)), "controller.tf.eps"),
    Case("unknown_plant_type", mutated(_set("plant.type", "bogus")), "plant.type", ("bogus",)),
    Case("unknown_controller_type", mutated(_set("controller.type", "pid")), "controller.type", ("pid",)),
    Case("mujoco_negative_kv", mutated(_set("plant", {"type": "mujoco", "kv": -1.0})), "plant.kv"),
    Case(
        "mujoco_rate_not_multiple_of_timestep",
        mutated(lambda d: d.update(plant={"type": "mujoco", "timestep": 0.003}, control_mode="zoh")),
        "control_rate_hz",
        ("timestep",),
    ),
    Case(
        "mujoco_continuous_mode", mutated(_set("plant", {"type": "mujoco"})), "control_mode", ("continuous",)
    ),
    Case("missing_reference", mutated(_no_reference), "reference", ("missing",)),
    Case("too_many_samples", mutated(_too_many_samples), "control_rate_hz", ("5e7",)),
    Case("set_without_equals", base_file, "foo", ("key=value",), args=("--set", "foo"), names_file=False),
    Case("set_empty_key", base_file, "=1", ("key=value",), args=("--set", "=1"), names_file=False),
    Case(
        "set_unknown_key",
        base_file,
        "controller.bogus",
        ("not part of",),
        args=("--set", "controller.bogus=1"),
    ),
    Case("set_wrong_type", base_file, "controller.k_g", ("fast",), args=("--set", "controller.k_g=fast")),
    Case("set_subkey_of_scalar", base_file, "duration.x", ("not a mapping",), args=("--set", "duration.x=1")),
]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``snakectl ARGS`` from the repository's root, in this process."""
    return hostile.cli(REPO, *args)


def assert_bad_input(
    proc: subprocess.CompletedProcess,
    out: Path,
    *,
    file: str | None,
    keys: tuple[str, ...] = (),
    expect: tuple[str, ...] = (),
    patterns: tuple[str, ...] = (),
) -> None:
    err = proc.stderr
    shown = f"exit {proc.returncode}\n--- stdout ---\n{proc.stdout}\n--- stderr ---\n{err}"
    assert proc.returncode == EXIT_BAD_INPUT, shown
    assert "Traceback" not in proc.stdout + err, shown
    if file is not None:
        assert file in err, f"the file {file} is not named\n{shown}"
    for key in keys:
        assert key in err, f"the key {key!r} is not named\n{shown}"
    for s in expect:
        assert s in err, f"{s!r} not in the message\n{shown}"
    for pat in patterns:
        assert re.search(pat, err), f"{pat!r} does not match the message\n{shown}"
    assert "Fix:" in err, shown
    text = err.strip()
    assert text, shown
    assert "\n\n" not in text and not any(not ln.strip() for ln in text.splitlines()), (
        f"not one paragraph\n{shown}"
    )
    assert len(text.splitlines()) <= 3, f"more than 3 lines\n{shown}"
    assert not (out / "summary.json").exists(), f"{out}/summary.json was written\n{shown}"
    assert not out.exists() or not list(out.rglob("summary.json")), shown
    assert not out.exists(), f"the run folder {out} was created\n{shown}"


def test_at_least_14_cases():
    assert len(CASES) >= 14
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_exits_2_with_one_paragraph(case: Case, tmp_path: Path):
    scen = case.build(tmp_path)
    out = tmp_path / "out"
    proc = run_cli("run", str(scen), "--out", str(out), *case.args)
    assert_bad_input(
        proc,
        out,
        file=str(scen) if case.names_file else None,
        keys=(case.key,) if case.key else (),
        expect=case.expect,
        patterns=case.patterns,
    )


def test_bad_second_scenario_runs_nothing(tmp_path: Path):
    """All scenarios are validated before any runs: a bad second file leaves no result at all."""
    good = base_file(tmp_path)
    bad_dir = tmp_path / "bad"
    bad_dir.mkdir()
    bad = mutated(_set("controller.k_g", "fast"))(bad_dir)
    out = tmp_path / "out"
    proc = run_cli("run", str(good), str(bad), "--out", str(out))
    assert_bad_input(proc, out, file=str(bad), keys=("controller.k_g",))


def test_out_is_an_existing_file(tmp_path: Path):
    """An --out that is a file cannot hold a run folder: bad input, not a traceback."""
    scen = base_file(tmp_path)
    out = tmp_path / "out"
    out.write_text("not a folder\n")
    proc = run_cli("run", str(scen), "--out", str(out))
    shown = f"exit {proc.returncode}\n--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"
    assert proc.returncode == EXIT_BAD_INPUT, shown
    assert "Traceback" not in proc.stdout + proc.stderr, shown
    assert str(out) in proc.stderr, shown
    assert "Fix:" in proc.stderr, shown
    assert len(proc.stderr.strip().splitlines()) <= 3, shown
    assert out.read_text() == "not a folder\n"


def test_valid_base_runs_and_writes_summary(tmp_path: Path):
    """Positive control: the shortened base scenario the bad cases are built from is valid."""
    scen = base_file(tmp_path)
    out = tmp_path / "out"
    proc = run_cli("run", str(scen), "--out", str(out))
    shown = f"exit {proc.returncode}\n--- stdout ---\n{proc.stdout}\n--- stderr ---\n{proc.stderr}"
    assert proc.returncode == 0, shown
    assert "Traceback" not in proc.stdout + proc.stderr, shown
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is True
    assert summary["scenario"] == "cli_errors_base"
    assert summary["plant"] == "kinematic"
    assert summary["duration_s"] == pytest.approx(0.5)
    m = summary["metrics"]
    for k in (
        "z_norm_max",
        "z_norm_final",
        "position_error_max_m",
        "heading_error_max_rad",
        "phi_abs_max_rad",
        "phi_gap_min_rad",
        "phi_dot_abs_max_rad_s",
    ):
        assert isinstance(m[k], float) and math.isfinite(m[k]), (k, m[k])
    assert len(m["windows"]) == 2
    for w, (t0, t1) in zip(m["windows"], [(0.0, 0.25), (0.25, 0.5)], strict=True):
        assert set(w) >= {"t0", "t1", "z_norm_max", "z_norm_final", "position_error_max_m", "z_decay_rate"}
        assert w["t0"] == pytest.approx(t0)
        assert w["t1"] >= t1 - 1e-9
    timing = summary["timing"]
    assert timing["wall_s"] > 0
    # the base scenario is the continuous-time loop: its time is the kernel's, per control step
    assert timing["controller_timing"] == "continuous" and timing["controller_us_median"] is None
    assert timing["loop_us_per_control_step"] > 0


def test_base_loads_via_api(tmp_path: Path):
    scen = load_scenario(base_file(tmp_path))
    assert scen.spec.duration == 0.5
    assert scen.n_steps == 1001


API_CASES = {
    "wrong_type_k_g": "controller.k_g",
    "singular_phi_equal": "initial.phi",
    "table_row_t1_not_after_t0": "reference.table[1].t1",
    "v_two_components": "reference.table[0].v",
    "missing_file": None,
}


@pytest.mark.parametrize("case_id", list(API_CASES))
def test_load_scenario_raises_with_key(case_id: str, tmp_path: Path):
    case = next(c for c in CASES if c.id == case_id)
    path = case.build(tmp_path)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    exc = info.value
    assert exc.key == API_CASES[case_id]
    assert exc.path == str(path)
    assert exc.fix and "Fix:" in exc.message
    assert str(path) in exc.message


def test_load_scenario_override_unknown_key(tmp_path: Path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(base_file(tmp_path), {"controller.bogus": 1})
    assert info.value.key == "controller.bogus"
