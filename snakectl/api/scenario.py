"""A scenario file, loaded with overrides written as Python keywords."""

from __future__ import annotations

from snakectl.io.loading import CommandLineValue
from snakectl.io.loading import load_scenario as _load
from snakectl.io.scenario import Scenario


def _plant(value):
    # a type name stands for that plant with its defaults, as --plant does; a command line's
    # --set plant=TEXT is the loader's to parse
    if isinstance(value, str) and not isinstance(value, CommandLineValue):
        return {"type": value}
    return value


def load_scenario(path, overrides=None, /, **keywords) -> Scenario:
    """Read, validate and check a scenario file, with overrides applied on top of it.

    Parameters
    ----------
    path : str or os.PathLike
        The scenario's YAML file (relative to the working directory), or the name of a shipped
        scenario (``"paper_section5"``; ``snakectl list``): a file that exists wins.
    overrides : mapping, optional
        Dotted keys to values, as one mapping (``{"controller.k_g": 2.0}``): applied before the
        keywords.
    **keywords
        Dotted keys, as ``snakectl run --set`` takes them, to Python values:
        ``load_scenario(path, duration=20, **{"controller.k_g": 2.0, "initial.g[0]": -1.0})``
        (gains in 1/s, times in s, lengths in m, angles in rad, as in the file). ``plant`` given
        a type name (``plant="mujoco"``) replaces the file's plant by that type with its
        defaults, as ``--plant`` does, before any other key is applied (so ``plant.friction``
        applies to it whatever the order); given a mapping, it replaces the plant mapping.

    Returns
    -------
    Scenario
        The validated scenario: its settings in ``.spec`` (the file's keys), its control period
        ``.dt`` (s) and ``.duration`` (s).

    Raises
    ------
    ScenarioError
        For anything that would make the run meaningless (an unknown key, a value out of range,
        a file that is missing or not YAML): its message is the one paragraph the command line
        prints, naming the file, the key, where the value came from (``from the keyword
        duration=-1``) and the fix.

    Examples
    --------
    >>> scen = load_scenario("paper_section5", **{"controller.k_g": 2.0})
    >>> scen.spec.controller.k_g
    2.0
    """
    merged = {}
    if "plant" in keywords:
        merged["plant"] = _plant(keywords["plant"])
    for key, value in dict(overrides or {}).items():
        merged[key] = _plant(value) if key == "plant" else value
    for key, value in keywords.items():
        if key != "plant":
            merged[key] = value
    return _load(path, merged, keywords=frozenset(keywords))


__all__ = ["load_scenario"]
