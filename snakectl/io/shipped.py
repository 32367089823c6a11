"""The scenarios and studies that ship inside the package, found by name.

They are package data (``snakectl/scenarios/*.yaml``, ``snakectl/studies/*.yaml``), read through
:mod:`importlib.resources`, so that an installed wheel runs them from any folder:
``snakectl run paper_section5`` is the shipped file, ``snakectl run ./paper_section5.yaml`` the
user's. A path that names an existing file always wins over a shipped name.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

#: The kinds of shipped files: their folder inside the package.
KINDS = {"scenario": "scenarios", "study": "studies"}


def folder(kind: str) -> Path:
    """The folder of the shipped files of a kind (``"scenario"`` or ``"study"``).

    Raises
    ------
    RuntimeError
        When the package is not installed as files (a zip import): the MuJoCo models and the
        shipped files must be on a file system.
    """
    root = resources.files("snakectl") / KINDS[kind]
    if not isinstance(root, Path):
        raise RuntimeError(
            f"snakectl's {KINDS[kind]} are not files on disk ({root!r}): install the package as "
            "files (pip install snakectl), not as a zip."
        )
    return root


def names(kind: str = "scenario") -> list[str]:
    """The names of the shipped files of a kind, sorted."""
    return sorted(p.stem for p in folder(kind).glob("*.yaml"))


def shipped(name: str, kind: str = "scenario") -> Path | None:
    """The shipped file a name stands for, or None.

    Parameters
    ----------
    name : str
        A bare name (``paper_section5``, or ``paper_section5.yaml``): no folder in it.
    kind : {"scenario", "study"}
    """
    text = str(name)
    if not text or "/" in text or "\\" in text:
        return None
    stem = text.removesuffix(".yaml")
    path = folder(kind) / f"{stem}.yaml"
    return path if path.is_file() else None


def resolve(path, kind: str = "scenario") -> Path:
    """A path as given if it is a file, else the shipped file of that name, else the path as
    given (for the caller to refuse with its own message)."""
    p = Path(path)
    if p.is_file():
        return p
    return shipped(str(path), kind) or p


@dataclass(frozen=True)
class Entry:
    """One shipped file, as ``snakectl list`` shows it.

    Attributes
    ----------
    name : str
    kind : str
        ``scenario`` or ``study``.
    path : Path
        The file inside the installed package.
    description : str
        Its ``description:`` key, on one line.
    plant : str or None
        A scenario's plant type (``kinematic``, ``mujoco``); None for a study.
    """

    name: str
    kind: str
    path: Path
    description: str
    plant: str | None = None


def catalog(kind: str = "scenario") -> list[Entry]:
    """Every shipped file of a kind with its description (read from the file, not validated)."""
    import yaml

    out = []
    for stem in names(kind):
        path = folder(kind) / f"{stem}.yaml"
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        text = " ".join(str(data.get("description", "")).split())
        plant = (data.get("plant") or {}).get("type", "kinematic") if kind == "scenario" else None
        out.append(Entry(stem, kind, path, text, plant))
    return out


__all__ = ["KINDS", "Entry", "catalog", "folder", "names", "resolve", "shipped"]
