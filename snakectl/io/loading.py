"""Reading a scenario file: YAML, overrides, the schema, and the checks that need more than one
key. Every problem is a :class:`~snakectl.io.errors.ScenarioError` naming the file, the key and
the fix."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from snakectl.io.errors import ScenarioError, format_validation
from snakectl.io.scenario import RESERVED_COLUMNS, Scenario
from snakectl.io.schema import scenario_model
from snakectl.kinematics.snake import det_A_phi, near_singular

#: Most control instants a run may have (duration x control rate).
MAX_STEPS = 5e7
_MAX_STEPS_TEXT = "5e7"


def load_scenario(path, overrides: dict | None = None) -> Scenario:
    """Read, validate and check a scenario file.

    Parameters
    ----------
    path : str or Path
        The YAML file.
    overrides : dict, optional
        Dotted keys to values, applied on top of the file (``{"control_rate_hz": 1000}``).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With the file, the key and the fix, for anything that would make the run meaningless.
    """
    p = Path(path)
    if not p.is_file():
        raise ScenarioError(
            str(p),
            None,
            "the file does not exist." if not p.exists() else "this is not a file.",
            "give the path of a scenario YAML file, e.g. scenarios/paper_section5.yaml.",
        )
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(
            str(p),
            None,
            f"the file cannot be read ({exc}).",
            "check its permissions and that it is UTF-8 text.",
        ) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        prob = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(
            str(p),
            None,
            f"the YAML does not parse{where}: {prob}.",
            "correct the syntax there (indentation, colons, brackets).",
        ) from None
    if data is None:
        raise ScenarioError(
            str(p),
            None,
            "the file is empty.",
            "write a scenario mapping; scenarios/paper_section5.yaml is an example.",
        )
    if not isinstance(data, dict):
        raise ScenarioError(
            str(p),
            None,
            f"the top level is a {type(data).__name__}, not a mapping.",
            "write the scenario as 'key: value' lines.",
        )
    for dotted, value in (overrides or {}).items():
        _set_dotted(data, dotted, value, str(p))
    try:
        spec = scenario_model().model_validate(data)
    except ValidationError as exc:
        raise format_validation(str(p), exc, data) from None
    scen = Scenario(p, spec, text)
    check_run_name(str(p), spec.name)
    check_semantics(scen)
    return scen


def _set_dotted(data: dict, dotted: str, value, path: str) -> None:
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        nxt = node.get(k)
        if nxt is None:
            nxt = node[k] = {}
        if not isinstance(nxt, dict):
            raise ScenarioError(
                path,
                dotted,
                f"'{k}' is not a mapping, so it has no sub-keys.",
                "override the whole key instead.",
            )
        node = nxt
    node[keys[-1]] = value


#: Longest scenario name, in characters and in UTF-8 bytes: the name is a folder's name, and file
#: systems allow 255 bytes per name.
MAX_NAME_CHARS = 100
MAX_NAME_BYTES = 200


def check_run_name(path: str, name: str) -> None:
    """The scenario's ``name`` must be one safe path component: it becomes the run folder
    ``runs/NAME`` (or ``OUT/NAME`` in a batch), which must stay inside its parent folder.

    Refused: empty, ``.`` or ``..``, a path separator (``/`` or ``\\``, so also an absolute
    path), NUL or another control character, leading or trailing spaces, more than
    :data:`MAX_NAME_CHARS` characters or :data:`MAX_NAME_BYTES` bytes of UTF-8.
    """
    fix = "give 'name' a plain folder name such as paper_section5 (letters, digits, '_', '-', '.')."
    problem = None
    if not name:
        problem = "the name is empty."
    elif name in (".", ".."):
        problem = f"the name {name!r} is not a folder of its own (it means the current or parent folder)."
    elif "/" in name or "\\" in name:
        problem = (
            f"the name {name[:60]!r} contains a path separator, so its run folder would not be one folder."
        )
    elif any(ord(c) < 32 or 127 <= ord(c) < 160 for c in name):
        problem = "the name contains a NUL or another control character."
    elif name != name.strip():
        problem = f"the name {name!r} begins or ends with white space."
    elif len(name) > MAX_NAME_CHARS:
        problem = f"the name has {len(name)} characters, more than {MAX_NAME_CHARS}."
    else:
        try:
            size = len(name.encode("utf-8"))
        except UnicodeEncodeError:
            problem = "the name is not valid Unicode text (a lone surrogate)."
        else:
            if size > MAX_NAME_BYTES:
                problem = f"the name takes {size} bytes in UTF-8, more than {MAX_NAME_BYTES}."
    if problem is not None:
        raise ScenarioError(path, "name", problem + " It becomes the name of the run folder.", fix)


def check_semantics(scen: Scenario) -> None:
    """Checks that need more than one key: table coverage, run size, control mode against the
    components, control period against the plant, a singular initial shape.

    (The reference shape cannot be singular: eta_r1 - eta_r2 = 2 tan gamma* > 0 by (36).)
    """
    path = str(scen.path)
    spec = scen.spec
    ref = spec.reference
    if (ref.table is None) == (ref.generator is None):
        raise ScenarioError(
            path,
            "reference",
            "give exactly one of 'table' and 'generator'.",
            "keep the table, or replace it by a generator (scenarios/README.md).",
        )
    try:
        rows = ref.rows
    except Exception as exc:  # a generator's own code: report it, never a traceback
        raise ScenarioError(
            path,
            "reference.generator",
            f"the {ref.generator.type} generator did not give valid table rows ({type(exc).__name__}: "
            f"{' '.join(str(exc).split())[:300]}).",
            "correct the generator's settings, or its rows() (each row a mapping t0, t1, v, dv_dt).",
        ) from None
    where = "reference.table" if ref.table is not None else f"reference.generator ({ref.generator.type})"
    t = 0.0
    for k, row in enumerate(rows):
        if abs(row.t0 - t) > 1e-9:
            raise ScenarioError(
                path,
                f"{where}[{k}].t0",
                f"row {k} starts at t0 = {row.t0} s, but the rows must be contiguous from t = 0 "
                f"and the previous row ends at t = {t} s.",
                f"set t0 = {t} (or change the previous row's t1).",
            )
        if not row.t1 > row.t0:
            raise ScenarioError(
                path,
                f"{where}[{k}].t1",
                f"t1 = {row.t1} s is not after t0 = {row.t0} s.",
                "give each row a positive length, t1 > t0.",
            )
        t = row.t1
    if t + 1e-9 < spec.duration:
        raise ScenarioError(
            path,
            where,
            f"the table ends at t = {t} s, before the end of the run (duration = {spec.duration} s).",
            "add rows up to the duration, or shorten 'duration'.",
        )
    n = scen.duration * spec.control_rate_hz
    if n > MAX_STEPS:
        raise ScenarioError(
            path,
            "control_rate_hz",
            f"duration x control_rate_hz = {n:.3g} control steps is more than {_MAX_STEPS_TEXT}.",
            "lower the control rate or the duration.",
        )
    if scen.time_scale != 1.0 and not hasattr(spec.controller, "time_scaled"):
        raise ScenarioError(
            path,
            "time_scale",
            f"the {spec.controller.type} controller does not say how to slow down (its spec has no "
            "time_scaled method).",
            "use time_scale: 1, or give the controller's spec a time_scaled(s) method.",
        )
    controller = scen.build_controller()
    names = controller.signals.names
    clash = sorted(set(names[1:]) & set(RESERVED_COLUMNS))
    if names[:1] != ("phi_dot_cmd",) or controller.signals.slice("phi_dot_cmd") != slice(0, 2) or clash:
        raise ScenarioError(
            path,
            "controller.type",
            f"the {spec.controller.type} controller's signals {names} must start with phi_dot_cmd (2 "
            f"numbers) and must not reuse the names of the run's own columns ({', '.join(clash) or '-'}).",
            "build them with Signals.of_controller([...]) and rename the clashing diagnostics.",
        )
    if spec.control_mode == "continuous":
        plant_ok = getattr(type(spec.plant), "supports_continuous", False)
        ctrl_ok = plant_ok and controller.continuous() is not None
        if not ctrl_ok:
            raise ScenarioError(
                path,
                "control_mode",
                "'continuous' integrates the closed loop of a controller's continuous form with the "
                f"kinematic model; it cannot drive the {spec.plant.type} plant with a "
                f"{spec.controller.type} controller.",
                "use control_mode: zoh.",
            )
    check_period = getattr(spec.plant, "control_period_problem", None)
    problem = check_period(scen.dt) if check_period is not None else None
    if problem is not None:
        timestep = getattr(spec.plant, "timestep", None)
        fix = (
            f"choose control_rate_hz = {1.0 / timestep:g} / n for a whole n, or change plant.timestep."
            if timestep
            else "choose another control_rate_hz."
        )
        raise ScenarioError(path, "control_rate_hz", problem + ".", fix)
    phi = scen.initial_phi()
    margin = spec.stop.singular_margin
    if near_singular(phi[0], phi[1], margin) or abs(det_A_phi(phi)) < 1e-9:
        raise ScenarioError(
            path,
            "initial.phi",
            f"the initial shape phi = ({phi[0]:.4g}, {phi[1]:.4g}) rad is singular or within "
            f"{margin} rad of a singularity (phi_i = +-pi or phi1 = phi2), where A_phi cannot be "
            "inverted and the controller is undefined.",
            "choose joint angles in (-pi, pi) with phi1 != phi2, e.g. 'nominal'.",
        )


__all__ = [
    "MAX_NAME_BYTES",
    "MAX_NAME_CHARS",
    "MAX_STEPS",
    "check_run_name",
    "check_semantics",
    "load_scenario",
]
