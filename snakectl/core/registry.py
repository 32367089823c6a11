"""One registry of the components of a run: plants, controllers, reference generators, metric terms.

An entry is a type name, the pydantic spec that configures it (the scenario's ``plant:``,
``controller:`` or ``reference.generator:`` mapping, validated strictly) and a factory that
builds the component from a validated spec. The scenario schema builds its unions from the
entries, the CLI its ``--plant`` choices, and the error messages their lists of types, so a new
component is one module and one :func:`register` call (``docs/extending.md``).

Metric terms are not named by a scenario: every registered term that applies to a run is folded
into its summary (:class:`snakectl.analysis.metrics.OnlineMetrics`), its spec built from its
defaults.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

from snakectl.core.spec import Spec

#: The kinds of component, with the scenario key that selects one (None: no key selects it; every
#: registered metric term that applies to a run is folded into its summary).
KINDS = {
    "plant": "plant",
    "controller": "controller",
    "generator": "reference.generator",
    "metric": None,
    "perturbation": "perturbations",
}


@dataclass(frozen=True)
class Component:
    """A registered component.

    Attributes
    ----------
    kind : str
        ``"plant"``, ``"controller"``, ``"generator"`` or ``"metric"``.
    type : str
        The value of the spec's ``type`` key that selects it.
    spec : type
        The pydantic model (a :class:`snakectl.core.spec.Spec`) of its settings; its ``type``
        field is ``Literal[type]``.
    factory : callable
        Builds the component from a validated spec. Plants: ``factory(spec, gamma)`` (gamma*,
        rad, places R_c on the body); controllers: ``factory(spec)``; generators:
        ``factory(spec)`` returning the reference table rows; metric terms:
        ``factory(spec, context)`` (a :class:`snakectl.analysis.metrics.MetricContext`) returning
        the term (a :class:`snakectl.analysis.metrics.MetricTerm`), or None where it does not
        apply to the run; perturbation terms (a key ``perturbations.NAME`` of a scenario, absent:
        off): ``factory(spec, dt)`` returning the channel stages it adds
        (:class:`snakectl.sim.channel.Stage`, control period dt in s).
    summary : str
        One line for listings and error messages.
    """

    kind: str
    type: str
    spec: type
    factory: Callable
    summary: str = ""


_ENTRIES: dict[str, dict[str, Component]] = {kind: {} for kind in KINDS}
_version = 0


def register(kind: str, type: str, spec: type, factory: Callable, summary: str = "") -> Component:
    """Register a component so that scenarios can name it.

    Parameters
    ----------
    kind : {"plant", "controller", "generator", "metric"}
    type : str
        The type name scenarios use (``controller: {type: NAME, ...}``); a metric term's name is
        that of its block in the summary (``metrics.NAME``) unless it is built in.
    spec : type
        Its pydantic settings model; must declare ``type: Literal[NAME]``.
    factory : callable
        See :class:`Component`.
    summary : str
        One line of documentation.

    Returns
    -------
    Component

    Raises
    ------
    ValueError
        On an unknown kind, a spec that is not a :class:`snakectl.core.spec.Spec`, a spec whose
        ``type`` field does not accept the name, a metric spec that cannot be built from its
        defaults (no scenario key configures it), or a name already registered with another spec
        (the same spec registered again is accepted).
    """
    global _version
    if kind not in _ENTRIES:
        raise ValueError(f"unknown component kind {kind!r}; one of {sorted(_ENTRIES)}")
    if not (inspect.isclass(spec) and issubclass(spec, Spec)):
        raise ValueError(f"the spec of {kind} {type!r} must be a subclass of snakectl.Spec, got {spec!r}")
    field = getattr(spec, "model_fields", {}).get("type")
    if field is None or getattr(field.annotation, "__args__", None) != (type,):
        raise ValueError(f"{spec.__name__} must declare the field type: Literal[{type!r}]")
    if kind == "metric":
        required = [n for n, f in spec.model_fields.items() if f.is_required()]
        if required:
            raise ValueError(
                f"{spec.__name__}: every field of a metric term's spec needs a default (no scenario key "
                f"sets it), and {', '.join(required)} has none"
            )
    old = _ENTRIES[kind].get(type)
    same_class = old is not None and (old.spec.__module__, old.spec.__qualname__) == (
        spec.__module__,
        spec.__qualname__,
    )  # the same module loaded again
    if old is not None and old.spec is not spec and not same_class:
        raise ValueError(f"a {kind} named {type!r} is already registered ({old.spec.__name__})")
    entry = Component(kind=kind, type=type, spec=spec, factory=factory, summary=summary)
    _ENTRIES[kind][type] = entry
    _version += 1
    return entry


def unregister(kind: str, type: str) -> None:
    """Remove a registered component (for tests and notebooks that register one for a while).

    Parameters
    ----------
    kind : str
        ``"controller"``, ``"plant"``, ``"generator"`` (a reference generator) or ``"metric"``:
        the kind it was registered as.
    type : str
        The name scenarios give it (their ``type`` key).

    Raises
    ------
    KeyError
        No such component is registered.
    """
    global _version
    del _ENTRIES[kind][type]
    _version += 1


def get(kind: str, type: str) -> Component:
    """The entry of a registered component (KeyError naming the registered types if absent)."""
    try:
        return _ENTRIES[kind][type]
    except KeyError:
        raise KeyError(f"no {kind} named {type!r} is registered; registered: {types(kind)}") from None


def types(kind: str) -> tuple[str, ...]:
    """Registered type names of a kind, in registration order."""
    return tuple(_ENTRIES[kind])


def components(kind: str) -> tuple[Component, ...]:
    """Registered entries of a kind, in registration order."""
    return tuple(_ENTRIES[kind].values())


def version() -> int:
    """A counter that grows with every registration (schemas built from the registry cache on it)."""
    return _version


__all__ = ["KINDS", "Component", "components", "get", "register", "types", "unregister", "version"]
