"""The package's architecture, enforced: imports go one way, and nobody imports a private name.

Every module belongs to a layer (its first sub-package under ``snakectl``); it may import from its
own layer and from lower ones only. The order is the one of ``docs/layout.md``::

    core, lie < kinematics < control, reference < plants < sim < analysis < io < study, envs < api < cli
"""

import ast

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
    """(module, names, line) for every import of snakectl in a source; ``from a import b``
    where ``a.b`` is a module counts as importing ``a.b``."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("snakectl"):
                    yield a.name, [], node.lineno
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("snakectl"):
            names = [a.name for a in node.names]
            modules = [n for n in names if f"{node.module}.{n}" in SOURCES]
            yield node.module, [n for n in names if n not in modules], node.lineno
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
