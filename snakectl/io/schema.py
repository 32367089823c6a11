"""The scenario schema: the static keys, and the component keys built from the registry.

``plant:``, ``controller:`` and ``reference.generator:`` are unions of the registered specs,
selected by their ``type`` key; :func:`scenario_model` builds the schema from the registry as
it is (and rebuilds it after a new registration), so a component registered from a plugin is
validated and documented like a built-in one.
"""

import functools
from typing import Annotated, Literal, Union

from pydantic import BaseModel, Discriminator, Field, Tag, create_model, field_validator

import snakectl.control
import snakectl.plants
import snakectl.reference  # noqa: F401  (registers the built-in generators)
from snakectl.core import registry
from snakectl.core.spec import MAX_TIME_S, Pose, Rate, Spec, Vec2, bounded
from snakectl.reference.spec import ReferenceSpecBase
from snakectl.sim.channel import PerturbationSpec
from snakectl.sim.governor import GovernorSpec
from snakectl.sim.run import CONTROL_MODES
from snakectl.sim.stop import StopSpec

#: The type a component key takes when its mapping names none.
DEFAULT_TYPES = {"plant": "kinematic", "controller": "tf", "generator": None}
#: Where each kind of component sits in a scenario, as a key path.
#: One slow-down factor s.
_Scale = Annotated[float, Field(ge=1.0, le=1000.0)]

UNION_PATHS = {("plant",): "plant", ("controller",): "controller", ("reference", "generator"): "generator"}


class InitialSpec(Spec):
    """Initial state of the snake and of the controller."""

    g: Pose = [0.0, 0.0, 0.0]
    """Pose of R_c at t = 0: x m, y m, theta rad, each within +-1e6 (1000 km: beyond it float64 no longer
    resolves the controller's errors).
    """
    phi: Vec2 | Literal["nominal"] = "nominal"
    """Joint angles at t = 0, ``[phi1, phi2]`` rad, or ``nominal`` for (2 gamma*, -2 gamma*); refused if
    within ``stop.singular_margin`` of a singular shape (phi_i = +-pi or phi1 = phi2).
    """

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


class VideoCameraSpec(Spec):
    """The video's camera: it looks at the mid segment's axle (P_c) and follows it."""

    distance_m: bounded(0.1, 1e3) = 6.0
    """Distance from P_c, m."""
    azimuth_deg: bounded(-360.0, 360.0) = 120.0
    """Azimuth of the camera about the vertical, degrees (MuJoCo's convention)."""
    elevation_deg: bounded(-89.0, 89.0) = -30.0
    """Elevation, degrees (negative: looking down)."""


class VideoSpec(Spec):
    """An MP4 of a MuJoCo run, rendered offscreen (EGL) from the bodies' logged poses."""

    enabled: bool = False
    """Render ``video.mp4`` into the run folder and show it in the recording (MuJoCo plant only)."""
    width: Annotated[int, Field(ge=16, le=3840, multiple_of=16)] = 640
    """Frame width, px (a multiple of 16, as H.264 encoders want)."""
    height: Annotated[int, Field(ge=16, le=2160, multiple_of=16)] = 480
    """Frame height, px (a multiple of 16)."""
    fps: bounded(1.0, 240.0) = 30.0
    """Frames per second of video time."""
    playback_speed: bounded(1e-3, 1e3) = 1.0
    """Simulated seconds per second of video (2: twice as fast as the simulation); the video holds
    duration x fps / playback_speed frames.
    """
    camera: VideoCameraSpec = VideoCameraSpec()
    """The camera that follows the snake."""


class OutputSpec(Spec):
    """What a run writes besides ``summary.json``."""

    record_rate_hz: Rate = 100.0
    """Rate of ``timeseries.npz`` and of the recording, Hz: at most ``control_rate_hz`` (a sample is a control
    instant; a higher rate is refused, not clamped) and at least 1 / duration (two samples a run); metrics
    always use every control sample.
    """
    figures: bool = True
    """Write the PNG figures."""
    video: VideoSpec = VideoSpec()
    """An MP4 of the run (MuJoCo plant only), also shown in the recording."""


class ExpectSpec(Spec):
    """A bound on a summary metric (see :mod:`snakectl.analysis.checks`)."""

    metric: Annotated[str, Field(min_length=1)]
    """Dotted path in ``summary.json`` (``completed``, ``slip.worst_wheel_lateral_rms_pct``, ...); a bare
    name is read under ``metrics``.
    """
    window: Annotated[int, Field(ge=0)] | None = None
    """Index of a reference-table row: the metric of ``metrics.windows[window]`` (``z_norm_max``,
    ``z_norm_final``, ``position_error_max_m``, ``z_decay_rate``; with a slip log
    ``slip.worst_wheel_lateral_rms_pct``, ``slip.friction_use_max``, ``slip.liftoff_fraction_max``, ...).
    """
    breakpoint: Annotated[int, Field(ge=0)] | None = None
    """Index of a row boundary (0: the start of row 1): the metric of ``metrics.breakpoints[...]`` (``jump``,
    ``jump_ratio`` = jump / typical per-sample change, ``z_before``, ``z_after``).
    """
    min: float | None = None
    """Lower bound."""
    max: float | None = None
    """Upper bound."""
    equals: bool | int | float | str | None = None
    """Exact value (e.g. ``completed: true``)."""
    stat: Literal["each", "median", "mean", "min", "max", "fraction"] = "each"
    """Over the scenario's ``replicates``: ``each`` holds every replicate to the bound; ``median``,
    ``mean``, ``min``, ``max`` bound that statistic of the metric over the replicates that give it;
    ``fraction`` bounds the share of replicates (0 to 1) whose metric is true (``completed``).
    """
    note: str = ""
    """Why this bound: the claim, the measured value and its spread, the margin."""


class _ScenarioFields(Spec):
    """The static keys of a scenario, in file order around the component keys."""

    name: Annotated[str, Field(min_length=1)]
    """Name of the scenario (used for the default run folder ``runs/NAME``)."""
    description: str = ""
    """Free text."""
    duration: bounded(0.0, MAX_TIME_S / 10)
    """Simulated time, s (0 < duration <= 1e6, 11.6 days); with ``time_scale`` s the run lasts duration x
    s.
    """
    control_rate_hz: Rate = 1000.0
    """Controller rate, Hz: the hold period in ``zoh`` mode, the RK4 step in ``continuous`` mode (0 < rate <=
    1e5; duration x rate <= 5e7; the period 1 / rate no longer than the run).
    """
    control_mode: Literal["zoh", "continuous"] = "zoh"
    """``zoh``: digital controller, joint-rate command held over each period; ``continuous``: the
    continuous-time closed loop of Theorem 1, integrated by RK4 with the law at every stage (kinematic
    plant, a controller with a continuous form).
    """
    seed: Annotated[int, Field(ge=0, le=2**63 - 1000)] = 0
    """Seed (>= 0) of every random draw: the sensor noise and the MuJoCo wheel frictions and terrain of
    `perturbations` (each from its own stream of the seed); the same seed gives the same run."""
    replicates: Annotated[int, Field(ge=1, le=1000)] = 1
    """How many runs ``snakectl check`` and the regression tests hold the ``expect:`` bounds over: the
    seeds ``seed``, ``seed + 1``, ..., every other key alike (``snakectl run`` and a study's points run
    ``seed`` alone). Each bound's ``stat`` says which statistic of the replicates it bounds. For figures
    that spread with the draws of ``perturbations`` (a terrain, sensor noise): a bound on one draw is a
    bound on luck; a check refuses replicates of a scenario that draws nothing from its seed.
    """
    time_scale: _Scale | Annotated[list[_Scale], Field(min_length=1)] = 1.0
    """Slow the scenario by s (1 <= s <= 1000) along the same path: duration and row times x s,
    velocities / s, ramp slopes / s^2, gains k_g, k_eta / s, beta / s^2; ``control_rate_hz`` is not
    scaled. A list gives one s per row of the reference table: each row is stretched by its own s
    (and the ramps of ``time_scale_ramp_s``), the reference continuous where s changes, the gains
    following s at every instant. With ``governor.enabled``: the s the run starts at.
    """
    time_scale_ramp_s: bounded(0.0, MAX_TIME_S, lo_open=False) = 0.0
    """With a ``time_scale`` list: paper seconds over which the slow-down passes from one row's s to
    the next's along a C2 smoothstep of 1/s, inside the faster row, beside the boundary's blend window
    (``reference.blend_s``), so that the joint-rate command does not step where s changes and the
    boundary is taken at the slower s (0: s steps at the row boundary).
    """
    governor: GovernorSpec = GovernorSpec()
    """An online reference governor: the reference's clock slows when the wheels' friction use nears a
    budget (:mod:`snakectl.sim.governor`)."""
    initial: InitialSpec = InitialSpec()
    """Initial state."""
    perturbations: PerturbationSpec = PerturbationSpec()
    """Sensor noise, delays, actuator limits, model mismatch and (MuJoCo) friction, payload, floor and
    pushes; none by default. See snakectl/scenarios/README.md, 'Perturbations'.
    """
    stop: StopSpec = StopSpec()
    """When a run gives up."""
    outputs: OutputSpec = OutputSpec()
    """What a run writes."""
    expect: list[ExpectSpec] = []
    """Bounds on the summary that ``snakectl check`` and ``tests/test_regression.py`` hold the run (or,
    with ``replicates``, the replicates) to."""


assert tuple(CONTROL_MODES) == _ScenarioFields.model_fields["control_mode"].annotation.__args__


def _type_tag(default):
    """A discriminator reading ``type`` from a mapping or a model, ``default`` when absent."""

    def tag(value):
        if isinstance(value, dict):
            return value.get("type", default)
        return getattr(value, "type", default)

    return tag


def component_union(kind: str):
    """The annotation of a component key: the registered specs of a kind, tagged by ``type``."""
    entries = registry.components(kind)
    if not entries:
        raise RuntimeError(f"no {kind} is registered")
    if len(entries) == 1:
        return entries[0].spec
    members = tuple(Annotated[e.spec, Tag(e.type)] for e in entries)
    return Annotated[Union[members], Discriminator(_type_tag(DEFAULT_TYPES[kind]))]  # noqa: UP007


def perturbation_model() -> type[PerturbationSpec]:
    """The ``perturbations:`` block with a key for every registered perturbation term (a
    plugin's; absent or null: off)."""
    extra = {
        e.type: (e.spec | None, Field(None, description=e.summary or e.spec.__doc__))
        for e in registry.components("perturbation")
    }
    return create_model(
        "PerturbationSpec", __base__=PerturbationSpec, __doc__=PerturbationSpec.__doc__, **extra
    )


@functools.cache
def _build(version: int) -> type[BaseModel]:
    reference_spec = create_model(
        "ReferenceSpec",
        __base__=ReferenceSpecBase,
        __doc__=ReferenceSpecBase.__doc__,
        generator=(
            component_union("generator") | None,
            Field(None, description="A named motion instead of a table; one of ``table`` and ``generator``."),
        ),
    )
    static = _ScenarioFields.model_fields
    fields = {}
    for name, info in static.items():
        fields[name] = (info.annotation, info)
        if name == "perturbations" and registry.components("perturbation"):
            model = perturbation_model()
            fields[name] = (model, Field(model(), description=info.description))
        if name == "time_scale":
            plant_default = registry.get("plant", DEFAULT_TYPES["plant"]).spec()
            ctrl_default = registry.get("controller", DEFAULT_TYPES["controller"]).spec()
            fields["plant"] = (component_union("plant"), Field(plant_default, description="The plant."))
            fields["controller"] = (
                component_union("controller"),
                Field(ctrl_default, description="The controller."),
            )
            fields["reference"] = (reference_spec, Field(..., description="The reference motion."))
    return create_model("ScenarioSpec", __base__=Spec, __doc__="A whole scenario file.", **fields)


def scenario_model() -> type[BaseModel]:
    """The scenario schema for the components registered now."""
    return _build(registry.version())


def model_at(loc) -> type[BaseModel] | None:
    """The settings model that holds the key at a pydantic error location (for 'did you mean').

    Union members are found through the type tag pydantic inserts right after a union key.
    """
    model = scenario_model()
    path: list[str] = []
    tag_kind = None
    for part in list(loc)[:-1]:
        if isinstance(part, int):
            continue
        if tag_kind is not None and part in registry.types(tag_kind):
            model = registry.get(tag_kind, part).spec
            tag_kind = None
            continue
        tag_kind = None
        field = model.model_fields.get(str(part))
        if field is None:
            return None
        path.append(str(part))
        subs = models_in(field.annotation)
        if not subs:
            return None
        kind = UNION_PATHS.get(tuple(path))
        model = subs[0] if kind is None or len(subs) == 1 else model_for_union(kind, subs)
        tag_kind = kind
    return model


def model_for_union(kind, subs):
    """The union's default member (the one a mapping without ``type`` selects)."""
    default = DEFAULT_TYPES[kind]
    return registry.get(kind, default).spec if default else subs[0]


def models_in(ann) -> list:
    """The pydantic models an annotation may hold (through Annotated, unions and lists)."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [ann]
    out = []
    for a in getattr(ann, "__args__", ()) or ():
        out += [m for m in models_in(a) if m not in out]
    return out


def key_of(loc) -> str:
    """A dotted key from a pydantic error location, without the union members' type tags."""
    parts: list[str] = []
    path: list[str] = []
    tag_kind = None
    for p in loc:
        if isinstance(p, int):
            parts.append(f"[{p}]")
            tag_kind = None
            continue
        if tag_kind is not None and p in registry.types(tag_kind):
            tag_kind = None
            continue  # the tag pydantic inserts after a union key
        if "[" in str(p) or "'" in str(p) or str(p).startswith("constrained-"):
            continue  # a validator's or a union member's tag, not a key
        parts.append(("." if parts else "") + str(p))
        path.append(str(p))
        tag_kind = UNION_PATHS.get(tuple(path))
    return "".join(parts)


__all__ = [
    "DEFAULT_TYPES",
    "UNION_PATHS",
    "ExpectSpec",
    "InitialSpec",
    "OutputSpec",
    "component_union",
    "key_of",
    "model_at",
    "models_in",
    "scenario_model",
]
