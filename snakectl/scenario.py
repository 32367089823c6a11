"""Scenario files: the schema, its defaults, validation, and what it builds.

A scenario is a YAML mapping validated strictly: unknown keys are refused, every value is
type- and range-checked, and every default is declared here, next to its documentation
(``scenarios/README.md`` lists them for users). Errors name the file, the key and the fix.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, ValidationError, field_validator

from snakectl.controller import ControllerConfig
from snakectl.errors import ScenarioError
from snakectl.kinematics import det_A_phi, nominal_stance
from snakectl.model import ModelConfig
from snakectl.open_loop import UndulationConfig
from snakectl.reference import Reference, Segment
from snakectl.transverse import TFParams

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)


class TFSpec(_Strict):
    """Transverse-function shaping of Section V (dimensionless)."""

    eps: PositiveFloat = 1.0
    eps31: PositiveFloat = 0.4
    eps32: PositiveFloat = 0.8
    eps54: PositiveFloat = 0.4
    d2: PositiveFloat = 2.0
    d3: PositiveFloat = 1.0


class ControllerSpec(_Strict):
    """The TF tracking law of Theorem 1."""

    type: Literal["tf"] = "tf"
    gamma: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = math.pi / 3
    """gamma*, rad: the angle of R_c with respect to the mid-segment."""
    k_g: PositiveFloat = 1.0
    """Gain on z_g, 1/s."""
    k_eta: PositiveFloat = 3.0
    """Gain on z_eta, 1/s."""
    variant: Literal["section5", "full"] = "section5"
    """``section5``: eta_r_dot not pre-compensated (the paper's run); ``full``: compensated."""
    tf: TFSpec = TFSpec()


class UndulationSpec(_Strict):
    """An open-loop undulation (see :class:`snakectl.open_loop.UndulationConfig`)."""

    type: Literal["undulation"]
    gamma: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = math.pi / 3
    """gamma*, rad: only places the frame R_c whose pose is recorded."""
    amplitude: Annotated[float, Field(ge=0.0, lt=math.pi)] = 0.4
    """rad."""
    frequency_hz: PositiveFloat = 0.1
    phase_lag: float = math.pi / 2
    """Lag of joint 2 behind joint 1, rad."""
    centre: Vec2 | Literal["nominal"] = "nominal"
    """Centre shape, rad, or ``nominal`` for (2 gamma*, -2 gamma*)."""
    ramp_s: Annotated[float, Field(ge=0.0)] = 2.0
    """Amplitude ramp, s."""
    k_phi: Annotated[float, Field(ge=0.0)] = 2.0
    """Joint-angle correction gain, 1/s (0: pure feedforward)."""


def _type_tag(default: str):
    """A discriminator reading ``type`` from a mapping or a model, ``default`` when absent."""

    def tag(value) -> str:
        if isinstance(value, dict):
            return value.get("type", default)
        return getattr(value, "type", default)

    return tag


_controller_type = _type_tag("tf")


AnyController = Annotated[
    Annotated[ControllerSpec, Tag("tf")] | Annotated[UndulationSpec, Tag("undulation")],
    Discriminator(_controller_type),
]


class RowSpec(_Strict):
    """One row of the reference table: v_r(t) = v + dv_dt (t - t0) on [t0, t1)."""

    t0: Annotated[float, Field(ge=0.0)]
    t1: Annotated[float, Field(gt=0.0)]
    v: Vec3
    dv_dt: Vec3 = [0.0, 0.0, 0.0]


class GeneratorSpec(_Strict):
    """A named reference motion, expanded into table rows (rest, ramp, motion, ramp, rest)."""

    type: Literal["straight_line", "circle", "figure_eight", "lateral_shift", "turn_in_place"]
    speed: PositiveFloat = 0.4
    """Longitudinal (lateral for lateral_shift) speed, m/s; unused by turn_in_place."""
    radius: PositiveFloat = 4.0
    """Circle and figure-eight radius, m."""
    rate: PositiveFloat = 0.4
    """Turn rate of turn_in_place, rad/s."""
    duration: PositiveFloat = 40.0
    """Time at full speed, s (figure_eight: per loop)."""
    ramp: Annotated[float, Field(ge=0.0)] = 5.0
    """Linear ramp up and down, s (0: steps)."""
    rest: Annotated[float, Field(ge=0.0)] = 5.0
    """Rest before and after, s."""

    def rows(self) -> list[dict]:
        """The table rows this motion stands for."""
        if self.type == "straight_line":
            legs = [(self.speed, 0.0, 0.0)]
        elif self.type == "circle":
            legs = [(self.speed, 0.0, self.speed / self.radius)]
        elif self.type == "figure_eight":
            w = self.speed / self.radius
            legs = [(self.speed, 0.0, w), (self.speed, 0.0, -w)]
        elif self.type == "lateral_shift":
            legs = [(0.0, -self.speed, 0.0)]
        else:
            legs = [(0.0, 0.0, self.rate)]
        rows, t = [], 0.0
        zero = [0.0, 0.0, 0.0]

        def add(t0, dur, v, dv=zero):
            rows.append({"t0": t0, "t1": t0 + dur, "v": list(v), "dv_dt": list(dv)})
            return t0 + dur

        if self.rest > 0:
            t = add(t, self.rest, zero)
        first, last = legs[0], legs[-1]
        if self.ramp > 0:
            t = add(t, self.ramp, zero, [c / self.ramp for c in first])
        for leg in legs:
            t = add(t, self.duration, leg)
        if self.ramp > 0:
            t = add(t, self.ramp, last, [-c / self.ramp for c in last])
        if self.rest > 0:
            t = add(t, self.rest, zero)
        return rows


class ReferenceSpec(_Strict):
    """The reference motion: a table of rows, or a named generator."""

    beta: PositiveFloat = 0.01
    """Regularisation of theta_r_dot / v_r1 in (36), (m/s)^2."""
    g0: Vec3 = [0.0, 0.0, 0.0]
    """g_r(0): x m, y m, theta rad."""
    table: Annotated[list[RowSpec], Field(min_length=1)] | None = None
    """Rows contiguous from t = 0 (each t0 equal to the previous t1), covering the duration."""
    generator: GeneratorSpec | None = None
    """A named motion instead of a table."""

    @property
    def rows(self) -> list[RowSpec]:
        """The table, given or generated."""
        if self.table is not None:
            return self.table
        return [RowSpec(**r) for r in self.generator.rows()]


class InitialSpec(_Strict):
    """Initial state of the snake and of the controller."""

    g: Vec3 = [0.0, 0.0, 0.0]
    """Pose of R_c at t = 0: x m, y m, theta rad."""
    phi: Vec2 | Literal["nominal"] = "nominal"
    """Joint angles at t = 0, rad, or ``nominal`` for (2 gamma*, -2 gamma*)."""

    @field_validator("phi", mode="before")
    @classmethod
    def _phi_form(cls, value):
        if value == "nominal":
            return value
        if (
            isinstance(value, list | tuple)
            and len(value) == 2
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)
        ):
            return [float(x) for x in value]
        raise ValueError("must be 'nominal' or a list of two joint angles in rad, e.g. [2.09, -2.09]")


class KinematicPlantSpec(_Strict):
    """The exact kinematic model (9)-(10) under a zero-order hold."""

    type: Literal["kinematic"] = "kinematic"
    max_phi_step: Annotated[float, Field(gt=0.0, le=0.1)] = 5e-3
    """Largest joint-angle change per RK4 sub-step, rad."""


def _model_default(name):
    return ModelConfig.__dataclass_fields__[name].default


class MujocoPlantSpec(_Strict):
    """The snake in MuJoCo (``models/scene.xml``, edited to these values)."""

    type: Literal["mujoco"]
    link_length: PositiveFloat = _model_default("link_length")
    """Axle-to-adjacent-joint distance, m (the controller's model assumes 1)."""
    wheel_radius: PositiveFloat = _model_default("wheel_radius")
    """m."""
    track: PositiveFloat = _model_default("track")
    """Distance between the two wheels of an axle, m."""
    segment_mass: PositiveFloat = _model_default("segment_mass")
    """kg per segment (wheels excluded)."""
    wheel_mass: PositiveFloat = _model_default("wheel_mass")
    """kg per wheel."""
    friction: PositiveFloat = _model_default("friction")
    """Sliding friction coefficient of the wheel-floor contact."""
    torsional_friction: Annotated[float, Field(ge=0.0)] = _model_default("torsional_friction")
    rolling_friction: Annotated[float, Field(ge=0.0)] = _model_default("rolling_friction")
    timestep: Annotated[float, Field(gt=0.0, le=0.01)] = _model_default("timestep")
    """Physics timestep, s."""
    integrator: Literal["Euler", "implicit", "implicitfast", "RK4"] = _model_default("integrator")
    cone: Literal["elliptic", "pyramidal"] = _model_default("cone")
    solref_timeconst: PositiveFloat | None = _model_default("solref_timeconst")
    """Contact time constant, s; null for 2 x timestep."""
    solref_dampratio: PositiveFloat = _model_default("solref_dampratio")
    kv: PositiveFloat = _model_default("kv")
    """Gain of the joint-velocity actuators, N m s/rad."""
    ctrl_limit: PositiveFloat = _model_default("ctrl_limit")
    """Joint-rate command range +-, rad/s."""
    force_limit: PositiveFloat = _model_default("force_limit")
    """Actuator torque range +-, N m."""
    settle_s: Annotated[float, Field(ge=0.0)] = 1.0
    """Settling time on the wheels before t = 0, s."""
    slip_rate_hz: PositiveFloat | None = None
    """Rate of the slip log, Hz; null for every physics step."""
    tilt_limit_rad: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = 0.5
    """A segment tilting more than this stops the run as tipped over, rad."""
    slew_limit: PositiveFloat | None = None
    """Largest rate of change of the joint-rate command, rad/s^2; null for none."""
    hold_gain: Annotated[float, Field(ge=0.0, le=200.0)] = 20.0
    """Joint-angle hold around the velocity servos, 1/s (0: plain velocity servo)."""


_plant_type = _type_tag("kinematic")


AnyPlant = Annotated[
    Annotated[KinematicPlantSpec, Tag("kinematic")] | Annotated[MujocoPlantSpec, Tag("mujoco")],
    Discriminator(_plant_type),
]


class StopSpec(_Strict):
    """When a run gives up."""

    singular_margin: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.02
    """Stop when a joint comes within this of pi or the two joints within this of each other, rad."""


class OutputSpec(_Strict):
    """What a run writes besides ``summary.json``."""

    record_rate_hz: Annotated[float, Field(gt=0.0)] = 100.0
    """Rate of the time-series file, Hz (metrics always use every control sample)."""
    figures: bool = True
    """Write the PNG figures."""


class ExpectSpec(_Strict):
    """A bound on a summary metric (see :mod:`snakectl.checks`)."""

    metric: Annotated[str, Field(min_length=1)]
    """Dotted path in summary.json; a bare name is looked up under ``metrics``."""
    window: Annotated[int, Field(ge=0)] | None = None
    """Index of a reference-table row: the metric of ``metrics.windows[window]``."""
    breakpoint: Annotated[int, Field(ge=0)] | None = None
    """Index of a row boundary: the metric of ``metrics.breakpoints[breakpoint]``."""
    min: float | None = None
    max: float | None = None
    equals: bool | int | float | str | None = None
    note: str = ""
    """Why this bound (what the paper claims, what was measured, the margin)."""


class ScenarioSpec(_Strict):
    """A whole scenario file."""

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    duration: PositiveFloat
    """Simulated time, s."""
    control_rate_hz: Annotated[float, Field(gt=0.0, le=100000.0)] = 1000.0
    """Rate of the controller, Hz: the hold period (zoh) or the RK4 step (continuous)."""
    control_mode: Literal["zoh", "continuous"] = "zoh"
    """``zoh``: a digital controller whose joint-rate command is held over each period;
    ``continuous``: the continuous-time closed loop of the paper, integrated by RK4 with the law
    evaluated at every stage (kinematic plant only)."""
    seed: Annotated[int, Field(ge=0)] = 0
    time_scale: Annotated[float, Field(ge=1.0, le=1000.0)] = 1.0
    """Slow the whole scenario down by this factor s >= 1 without changing its path: times
    (duration, table rows) are multiplied by s, velocities divided by s, ramp slopes by s^2,
    gains by s and beta by s^2. ``control_rate_hz`` is not scaled."""
    plant: AnyPlant = KinematicPlantSpec()
    controller: AnyController = ControllerSpec()
    reference: ReferenceSpec
    initial: InitialSpec = InitialSpec()
    stop: StopSpec = StopSpec()
    outputs: OutputSpec = OutputSpec()
    expect: list[ExpectSpec] = []
    """Bounds that ``snakectl check`` and the regression tests hold the run to."""


class Scenario:
    """A validated scenario and the objects it builds.

    Attributes
    ----------
    path : Path
        The file it came from.
    spec : ScenarioSpec
        The validated content, defaults filled in.
    text : str
        The file's text, as read.
    """

    def __init__(self, path: Path, spec: ScenarioSpec, text: str):
        self.path = path
        self.spec = spec
        self.text = text

    @property
    def dt(self) -> float:
        """Control period, s."""
        return 1.0 / self.spec.control_rate_hz

    @property
    def time_scale(self) -> float:
        """The slow-down factor s of ``time_scale``."""
        return self.spec.time_scale

    @property
    def duration(self) -> float:
        """Simulated time of the run, s: ``duration`` times the time scale."""
        return self.spec.duration * self.time_scale

    @property
    def rows(self) -> list[tuple[float, float]]:
        """The reference table's rows (t0, t1) on the run's (scaled) time axis, s."""
        s = self.time_scale
        return [(r.t0 * s, r.t1 * s) for r in self.spec.reference.rows]

    @property
    def n_steps(self) -> int:
        """Number of control instants, t = 0 .. duration inclusive."""
        return round(self.duration * self.spec.control_rate_hz) + 1

    @property
    def gamma(self) -> float:
        """gamma*, rad (places R_c on the mid-segment)."""
        return self.spec.controller.gamma

    @property
    def is_tf(self) -> bool:
        """Whether the controller is the TF law (else an open-loop gait)."""
        return self.spec.controller.type == "tf"

    def gait(self) -> UndulationConfig:
        """The open-loop gait, times scaled by the time scale."""
        c = self.spec.controller
        s = self.time_scale
        centre = nominal_stance(c.gamma) if c.centre == "nominal" else np.asarray(c.centre, float)
        return UndulationConfig(
            amplitude=c.amplitude,
            frequency_hz=c.frequency_hz / s,
            phase_lag=c.phase_lag,
            centre=(float(centre[0]), float(centre[1])),
            ramp_s=c.ramp_s * s,
            k_phi=c.k_phi / s,
        )

    def model_config(self) -> ModelConfig:
        """The MuJoCo model's settings (MuJoCo plant only)."""
        p = self.spec.plant
        keys = ModelConfig.__dataclass_fields__.keys() - {"gamma"}
        return ModelConfig(gamma=self.gamma, **{k: getattr(p, k) for k in keys})

    def controller_config(self) -> ControllerConfig:
        """The law's settings, gains divided by the time scale."""
        c = self.spec.controller
        s = self.time_scale
        return ControllerConfig(
            gamma=c.gamma,
            k_g=c.k_g / s,
            k_eta=c.k_eta / s,
            variant=c.variant,
            tf=TFParams(**c.tf.model_dump()),
        )

    def reference(self) -> Reference:
        """The reference on the run's time axis (times x s, velocities / s, slopes / s^2,
        beta / s^2), which traces the same path as the unscaled one."""
        r = self.spec.reference
        s = self.time_scale
        segs = [
            Segment(row.t0 * s, row.t1 * s, tuple(v / s for v in row.v), tuple(a / s**2 for a in row.dv_dt))
            for row in r.rows
        ]
        return Reference(segs, self.gamma, r.beta / s**2, r.g0)

    def initial_phi(self) -> np.ndarray:
        phi = self.spec.initial.phi
        if phi == "nominal":
            return nominal_stance(self.gamma)
        return np.asarray(phi, dtype=float)


#: Tags pydantic inserts into error locations after a discriminated-union field.
_UNION_TAGS = {"controller": ("tf", "undulation"), "plant": ("kinematic", "mujoco")}


def _key_of(loc) -> str:
    loc = list(loc)
    if len(loc) >= 2 and loc[0] in _UNION_TAGS and loc[1] in _UNION_TAGS[loc[0]]:
        del loc[1]
    parts = []
    for p in loc:
        if isinstance(p, int):
            parts.append(f"[{p}]")
        elif "[" in str(p) or "'" in str(p):
            continue  # a union member's type tag, not a key
        else:
            parts.append(("." if parts else "") + str(p))
    return "".join(parts)


def _allowed_keys(loc) -> list[str]:
    """Field names of the model that holds the key at loc."""
    model = ScenarioSpec
    loc = list(loc)
    if len(loc) >= 2 and loc[0] in _UNION_TAGS and loc[1] in _UNION_TAGS[loc[0]]:
        tag = loc.pop(1)
        holder = {
            "tf": ControllerSpec,
            "undulation": UndulationSpec,
            "kinematic": KinematicPlantSpec,
            "mujoco": MujocoPlantSpec,
        }[tag]
        if len(loc) == 2:
            return list(holder.model_fields)
        model = holder
        loc = loc[1:]
    for p in loc[:-1]:
        if isinstance(p, int):
            continue
        field = model.model_fields.get(str(p))
        if field is None:
            return []
        ann = field.annotation
        args = getattr(ann, "__args__", ()) or ()
        cand = [a for a in (ann, *args) if isinstance(a, type) and issubclass(a, BaseModel)]
        if not cand:
            return []
        model = cand[0]
    return list(model.model_fields)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


_FIXES = {
    "extra_forbidden": "remove the key or correct its spelling (scenarios/README.md lists every key).",
    "missing": "add the key (scenarios/README.md documents it).",
}


def _format_validation(path: str, err: ValidationError) -> ScenarioError:
    errors = err.errors()
    # an unknown key explains a missing one (a typo), so report unknown keys first
    errors.sort(key=lambda e: {"extra_forbidden": 0, "missing": 2}.get(e["type"], 1))
    first = errors[0]
    key = _key_of(first["loc"]) or None
    typ = first["type"]
    msg = first["msg"].removeprefix("Value error, ")
    fix = _FIXES.get(typ, "give a value of the documented type and range (scenarios/README.md).")
    if typ == "extra_forbidden":
        problem = "this key is not part of the scenario schema."
        close = difflib.get_close_matches(str(first["loc"][-1]), _allowed_keys(first["loc"]), n=1)
        if close:
            fix = (
                f"did you mean '{close[0]}'? Otherwise remove the key (scenarios/README.md lists every key)."
            )
    elif typ == "missing":
        problem = "this required key is missing."
    elif typ == "union_tag_invalid":
        ctx = first.get("ctx", {})
        problem = f"type {ctx.get('tag')!r} is not one of {ctx.get('expected_tags')}."
        fix = "set 'type' to one of those (scenarios/README.md)."
        key = (key + ".type") if key else "type"
    else:
        got = first.get("input")
        problem = f"{msg} (got {_short(got)})." if not isinstance(got, dict | list) else f"{msg}."
    more = len(errors) - 1
    if more:
        fix += f" {more} more problem(s) in this file will be reported once this one is fixed."
    return ScenarioError(path, key, problem, fix)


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
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as exc:
        raise _format_validation(str(p), exc) from None
    scen = Scenario(p, spec, text)
    _check_semantics(scen)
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


def _check_semantics(scen: Scenario) -> None:
    """Checks that need more than one key: a singular initial shape.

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
    t = 0.0
    for k, row in enumerate(ref.rows):
        if abs(row.t0 - t) > 1e-9:
            raise ScenarioError(
                path,
                f"reference.table[{k}].t0",
                f"row {k} starts at t0 = {row.t0} s, but the rows must be contiguous from t = 0 "
                f"and the previous row ends at t = {t} s.",
                f"set t0 = {t} (or change the previous row's t1).",
            )
        if not row.t1 > row.t0:
            raise ScenarioError(
                path,
                f"reference.table[{k}].t1",
                f"t1 = {row.t1} s is not after t0 = {row.t0} s.",
                "give each row a positive length, t1 > t0.",
            )
        t = row.t1
    if t + 1e-9 < spec.duration:
        raise ScenarioError(
            path,
            "reference.table",
            f"the table ends at t = {t} s, before the end of the run (duration = {spec.duration} s).",
            "add rows up to the duration, or shorten 'duration'.",
        )
    n = scen.duration * spec.control_rate_hz
    if n > 5e7:
        raise ScenarioError(
            path,
            "control_rate_hz",
            f"duration x control_rate_hz = {n:.3g} control steps is more than 5e7.",
            "lower the control rate or the duration.",
        )
    if spec.control_mode == "continuous" and (spec.plant.type != "kinematic" or not scen.is_tf):
        raise ScenarioError(
            path,
            "control_mode",
            "'continuous' integrates the closed loop of the TF law with the kinematic model; "
            f"it cannot drive the {spec.plant.type} plant with a {spec.controller.type} controller.",
            "use control_mode: zoh.",
        )
    if spec.plant.type == "mujoco":
        ratio = (1.0 / spec.control_rate_hz) / spec.plant.timestep
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ScenarioError(
                path,
                "control_rate_hz",
                f"the control period {1.0 / spec.control_rate_hz:.6g} s is not a whole number of "
                f"physics timesteps ({spec.plant.timestep:g} s), so a command could not be held for "
                "exactly one period.",
                f"choose control_rate_hz = {1.0 / spec.plant.timestep:g} / n for a whole n, "
                "or change plant.timestep.",
            )
    phi = scen.initial_phi()
    margin = scen.spec.stop.singular_margin
    if (
        abs(phi[0]) > math.pi - margin
        or abs(phi[1]) > math.pi - margin
        or abs(phi[0] - phi[1]) < margin
        or abs(det_A_phi(phi)) < 1e-9
    ):
        raise ScenarioError(
            path,
            "initial.phi",
            f"the initial shape phi = ({phi[0]:.4g}, {phi[1]:.4g}) rad is singular or within "
            f"{margin} rad of a singularity (phi_i = +-pi or phi1 = phi2), where A_phi cannot be "
            "inverted and the controller is undefined.",
            "choose joint angles in (-pi, pi) with phi1 != phi2, e.g. 'nominal'.",
        )


__all__ = ["Scenario", "ScenarioSpec", "load_scenario"]
