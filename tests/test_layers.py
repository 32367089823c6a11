"""The package's architecture, enforced: imports go one way, nobody imports a private name, the
modules of a layer import each other without a cycle, and only the plants reach the MuJoCo plant.

Every module belongs to a layer (its first sub-package under ``snakectl``); it may import from its
own layer and from lower ones only. The order is the one of ``docs/layout.md``::

    core, lie < kinematics < control, reference < plants < sim < analysis < io < study, envs < api < cli

Every import counts wherever it stands: at the top, inside a function (a lazy import is still a
dependency, only a later one), under ``if TYPE_CHECKING:`` (an annotation that names a higher
layer's type couples the two as much as a call does).
"""

import ast
import itertools

import pytest

from conftest import ROOT

PACKAGE = ROOT / "snakectl"
#: Rank of each layer; layers of equal rank do not import each other.
LAYERS = {
    "core": 0,
    "lie": 0,
    "kinematics": 1,
    "control": 2,
    "reference": 2,
    "plants": 3,
    "sim": 4,
    "analysis": 5,
    "io": 6,
    "study": 7,
    "envs": 7,
    "api": 8,
    "cli": 9,
}
#: The package's front door (it loads the public names lazily, from every layer).
FRONT = "snakectl"
#: An import inside a function and one under TYPE_CHECKING, for the checks' own tests.
LAZY = "def _later():\n    {}\n"
TYPING = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    {}\n"


def module_name(path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


SOURCES = {module_name(p): p.read_text() for p in sorted(PACKAGE.rglob("*.py"))}


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def imports_of(source: str):
    """(module, names, line) for every import of snakectl in a source, at any depth of its syntax
    tree (functions, ``TYPE_CHECKING`` blocks, ``try``).

    ``from a import b`` where ``a.b`` is a module counts as importing ``a.b``, and as importing
    ``a`` only when it also takes names of ``a`` itself: ``from a import b`` runs ``a`` first as
    ``import a.b`` does, and that parent-first order of every submodule import is no dependency
    on what ``a`` defines (else each package's ``__init__`` importing its submodules would be a
    cycle).
    """
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("snakectl"):
                    yield a.name, [], node.lineno
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("snakectl"):
            names = [a.name for a in node.names]
            modules = [n for n in names if f"{node.module}.{n}" in SOURCES]
            rest = [n for n in names if n not in modules]
            if rest or not modules:
                yield node.module, rest, node.lineno
            for n in modules:
                yield f"{node.module}.{n}", [], node.lineno


def violations(sources) -> list[str]:
    out = []
    for mod, source in sources.items():
        if mod == FRONT:
            continue
        mine = layer_of(mod)
        for target, _, line in imports_of(source):
            theirs = layer_of(target)
            if target == FRONT or theirs not in LAYERS:
                out.append(f"{mod}:{line} imports {target}, which is in no layer")
            elif LAYERS[theirs] > LAYERS[mine] or (LAYERS[theirs] == LAYERS[mine] and theirs != mine):
                out.append(f"{mod}:{line} ({mine}) imports {target} ({theirs})")
    return out


def private_imports(sources) -> list[str]:
    out = []
    for mod, source in sources.items():
        for target, names, line in imports_of(source):
            private_module = any(p.startswith("_") for p in target.split("."))
            private_names = [n for n in names if n.startswith("_")]
            if target != mod and (private_module or private_names):
                out.append(f"{mod}:{line} imports {target} {', '.join(private_names)}".rstrip())
    return out


#: The MuJoCo plant's package: only the plants import it (``snakectl/plants/__init__.py`` does, so
#: that importing the plants registers it); the layers above reach MuJoCo through the plant's
#: interface (its geometry, slip log and layout, drawing).
MUJOCO = "snakectl.plants.mujoco"
#: (module, import) pairs outside the plants that may import the MuJoCo package for now.
#: (module, MuJoCo module) imports allowed above plants/ besides the registry's: none.
SEAM_EXCEPTIONS: set[tuple[str, str]] = set()


def mujoco_names(sources) -> set[str]:
    """The names ``snakectl.plants`` takes from the MuJoCo package (eagerly or in its lazy
    ``__getattr__``): importing one of them from ``snakectl.plants`` reaches MuJoCo all the same."""
    return {
        n
        for target, names, _ in imports_of(sources["snakectl.plants"])
        if target == MUJOCO or target.startswith(MUJOCO + ".")
        for n in names
    }


def seam_violations(sources) -> list[str]:
    out = []
    through_front = mujoco_names(sources)
    for mod, source in sources.items():
        if mod == FRONT or mod == "snakectl.plants" or mod.startswith("snakectl.plants."):
            continue
        for target, names, line in imports_of(source):
            reaches = target == MUJOCO or target.startswith(MUJOCO + ".")
            if reaches and (mod, target) not in SEAM_EXCEPTIONS:
                out.append(f"{mod}:{line} imports {target}")
            elif target == "snakectl.plants" and through_front.intersection(names):
                taken = ", ".join(sorted(through_front.intersection(names)))
                out.append(f"{mod}:{line} imports {taken} of {target}")
    return out


def import_graph(sources) -> dict[str, dict[str, int]]:
    """Per module, the package's modules it imports, each with the line of its first import."""
    graph: dict[str, dict[str, int]] = {}
    for mod, source in sources.items():
        if mod == FRONT:
            continue
        edges = graph.setdefault(mod, {})
        for target, _, line in imports_of(source):
            if target in sources and target not in (mod, FRONT):
                edges.setdefault(target, line)
    return graph


def strongly_connected(graph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def shortest_cycle(graph, component) -> list[str]:
    """A shortest cycle through the first module of a component: ``[a, b, ..., a]``."""
    start, members = component[0], set(component)
    paths = {start: [start]}
    queue = [start]
    for v in queue:
        for w in graph[v]:
            if w == start:
                return [*paths[v], start]
            if w in members and w not in paths:
                paths[w] = [*paths[v], w]
                queue.append(w)
    raise AssertionError(f"{component} is not strongly connected")


def import_cycles(sources) -> list[str]:
    """Each cycle of imports, one per strongly connected component, as ``a:line -> b:line -> a``
    (the line of each module's import of the next) with the component's other modules."""
    graph = import_graph(sources)
    out = []
    for component in strongly_connected(graph):
        cycle = shortest_cycle(graph, component)
        text = " -> ".join(f"{a}:{graph[a][b]}" for a, b in itertools.pairwise(cycle)) + f" -> {cycle[0]}"
        rest = sorted(set(component) - set(cycle))
        out.append(text + (f" (and through {', '.join(rest)})" if rest else ""))
    return out


def test_every_module_is_in_a_known_layer():
    unknown = sorted(m for m in SOURCES if m != FRONT and layer_of(m) not in LAYERS)
    assert unknown == [], f"modules outside the layers {sorted(LAYERS)}: {unknown}"


def test_imports_are_absolute():
    relative = [
        f"{mod}:{node.lineno}"
        for mod, source in SOURCES.items()
        for node in ast.walk(ast.parse(source))
        if isinstance(node, ast.ImportFrom) and node.level
    ]
    assert relative == [], relative


def test_imports_go_one_way():
    bad = violations(SOURCES)
    assert bad == [], "imports against the layering:\n" + "\n".join(bad)


def test_no_module_imports_a_private_name_of_another():
    bad = private_imports(SOURCES)
    assert bad == [], "private imports:\n" + "\n".join(bad)


def test_only_the_plants_import_the_mujoco_plant():
    """Above the plants, MuJoCo is reached through the plant's interface: the wheel and segment
    names of its geometry, its slip log and layout, its drawing (with the terrain that loads its
    heights into a rendering model), never by importing ``snakectl.plants.mujoco``."""
    bad = seam_violations(SOURCES)
    assert bad == [], "imports of the MuJoCo plant outside snakectl/plants/:\n" + "\n".join(bad)


def test_the_modules_of_a_layer_import_each_other_without_a_cycle():
    """A cycle closed by a lazy import (inside a function, a package's ``__getattr__``) runs, but
    it makes neither module loadable, testable or replaceable without the other. The graph is the
    whole package's: a cycle across layers takes an upward import, which the direction check
    reports too."""
    bad = import_cycles(SOURCES)
    assert bad == [], "import cycles:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("module", "line", "expect"),
    [
        (
            "snakectl.plants.kinematic",
            "from snakectl.io.run import run_scenario",
            "(plants) imports snakectl.io.run",
        ),
        (
            "snakectl.reference.table",
            "from snakectl.control import tf",
            "(reference) imports snakectl.control.tf",
        ),
        ("snakectl.lie.se2", "import snakectl.kinematics.snake", "(lie) imports snakectl.kinematics.snake"),
        ("snakectl.sim.zoh", "import snakectl", "imports snakectl, which is in no layer"),
    ],
)
def test_the_direction_check_reports_an_upward_import(module, line, expect):
    sources = dict(SOURCES, **{module: line + "\n" + SOURCES[module]})
    assert any(expect in v for v in violations(sources)), violations(sources)


@pytest.mark.parametrize(
    ("module", "text", "expect"),
    [
        ("snakectl.plants.kinematic", LAZY.format("from snakectl.io.run import run_scenario"), "(plants)"),
        ("snakectl.analysis.slip", TYPING.format("from snakectl.io.scenario import Scenario"), "(analysis)"),
        (
            "snakectl.sim.zoh",
            "class _A:\n    def m(self):\n        try:\n            import snakectl.study.sweep\n"
            "        except ImportError:\n            pass\n",
            "(sim) imports snakectl.study.sweep",
        ),
    ],
)
def test_the_direction_check_sees_lazy_and_type_checking_imports(module, text, expect):
    sources = dict(SOURCES, **{module: SOURCES[module] + "\n" + text})
    assert any(expect in v for v in violations(sources)), violations(sources)


def test_a_submodule_taken_from_its_package_is_an_import_of_the_submodule_only():
    got = list(imports_of("from snakectl.plants.mujoco import kernels as K, model\n"))
    assert got == [("snakectl.plants.mujoco.kernels", [], 1), ("snakectl.plants.mujoco.model", [], 1)]
    got = list(imports_of("from snakectl.plants import base, Plant\n"))
    assert got == [("snakectl.plants", ["Plant"], 1), ("snakectl.plants.base", [], 1)]


@pytest.mark.parametrize(
    ("module", "text", "expect"),
    [
        ("snakectl.io.figures", "from snakectl.plants.mujoco.model import WHEELS", "imports " + MUJOCO),
        ("snakectl.io.video", LAZY.format("from snakectl.plants import mujoco"), "imports " + MUJOCO),
        ("snakectl.envs.gym", TYPING.format("import snakectl.plants.mujoco.plant"), "imports " + MUJOCO),
        # the plants' front re-exports the MuJoCo plant lazily: taking it from there reaches MuJoCo too
        ("snakectl.analysis.checks", "from snakectl.plants import MujocoPlant", "MujocoPlant of"),
        # the exception is one import of one module, not a licence for the module
        ("snakectl.sim.channel", "from snakectl.plants.mujoco.model import GAMMA", "imports " + MUJOCO),
    ],
)
def test_the_seam_check_reports_an_import_of_the_mujoco_plant(module, text, expect):
    sources = dict(SOURCES, **{module: SOURCES[module] + "\n" + text + "\n"})
    assert any(expect in v for v in seam_violations(sources)), seam_violations(sources)


def test_the_seam_check_lets_the_plants_import_the_mujoco_plant():
    line = "from snakectl.plants.mujoco.model import WHEELS\n"
    sources = dict(SOURCES, **{"snakectl.plants.kinematic": line + SOURCES["snakectl.plants.kinematic"]})
    assert seam_violations(sources) == seam_violations(SOURCES)


@pytest.mark.parametrize(
    ("module", "text", "expect"),
    [
        # two modules (so3 imports linalg), the closing import inside a function
        ("snakectl.lie.linalg", LAZY.format("from snakectl.lie.so3 import exp"), "lie.linalg:"),
        # closed through the package's front: plants/__init__.py imports base
        ("snakectl.plants.base", LAZY.format("from snakectl.plants import KinematicPlant"), "plants.base:"),
        # three modules (so3 imports jit, which imports sources), the closing import under TYPE_CHECKING
        ("snakectl.lie.sources", TYPING.format("import snakectl.lie.so3"), "lie.so3:"),
    ],
)
def test_the_cycle_check_reports_a_cycle(module, text, expect):
    sources = dict(SOURCES, **{module: SOURCES[module] + "\n" + text})
    found = set(import_cycles(sources)) - set(import_cycles(SOURCES))
    assert any(expect in c for c in found), found


@pytest.mark.parametrize(
    "line",
    [
        "from snakectl.plants.mujoco.plant import _BLOCK",
        "from snakectl.lie import _secret",
        "import snakectl._x",
    ],
)
def test_the_private_check_reports_a_private_import(line):
    sources = dict(SOURCES, **{"snakectl.io.run": line + "\n" + SOURCES["snakectl.io.run"]})
    assert len(private_imports(sources)) == 1, private_imports(sources)


def test_the_cache_key_sees_every_module_that_uses_numba():
    """The numba cache is named after the sources of the modules the parse in snakectl.lie.sources
    finds defining kernels, and of those they import: a module that uses numba or the package's
    decorators without the parse noticing could run stale compiled code after an edit."""
    from snakectl.lie.sources import kernel_modules

    seen = kernel_modules()
    users = [
        mod
        for mod, source in SOURCES.items()
        if any(w in source for w in ("snakectl.lie.jit", "import numba", "from numba", "lie import jit"))
    ]
    assert [m for m in users if m not in seen] == []
    # the decorators' own users are found as defining kernels, not only through their imports
    decorated = [m for m, s in SOURCES.items() if "@jit" in s or "@numba." in s or "= numba.njit" in s]
    assert decorated and [m for m in decorated if not seen.get(m)] == []


def test_the_layers_above_the_simulation_name_no_compiled_code():
    """Editing the analysis, the I/O, the studies or the command line recompiles nothing: no module
    of theirs is among those that name the numba cache."""
    from snakectl.lie.sources import kernel_modules

    high = [m for m in kernel_modules() if LAYERS.get(layer_of(m), 99) > LAYERS["sim"]]
    assert high == []
