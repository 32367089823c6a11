"""The numba cache's name and housekeeping (snakectl.lie.sources, snakectl.lie.jit): the name
changes with the sources a kernel can depend on and with nothing else, and old folders go.

Nothing here compiles: the digests are computed on a copy of the package's sources."""

import os
import shutil
import time

import pytest

from snakectl.lie.jit import prune_caches
from snakectl.lie.sources import kernel_modules, kernel_source_hash, package_root, source_hash


@pytest.fixture
def tree(tmp_path):
    """A copy of the package's sources (``tmp_path/snakectl``), to edit."""
    dst = tmp_path / "snakectl"
    shutil.copytree(package_root(), dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return dst


def append(path, text):
    path.write_text(path.read_text() + text)


def test_the_kernel_hash_is_stable_and_that_of_the_installed_package(tree):
    assert kernel_source_hash() == kernel_source_hash()
    assert kernel_source_hash(tree) == kernel_source_hash(tree) == kernel_source_hash(package_root())


def test_a_new_pure_python_module_changes_the_sources_hash_only(tree):
    kernels, every = kernel_source_hash(tree), source_hash(None, root=tree)
    (tree / "control" / "_probe_plain.py").write_text('"""A controller without kernels."""\n\nimport math\n')
    assert source_hash(None, root=tree) != every
    assert kernel_source_hash(tree) == kernels


def test_editing_a_module_no_kernel_imports_keeps_the_kernel_hash(tree):
    kernels = kernel_source_hash(tree)
    assert "snakectl.io.run" not in kernel_modules(tree)
    append(tree / "io" / "run.py", "\nX = 1\n")
    assert kernel_source_hash(tree) == kernels


@pytest.mark.parametrize(
    "module",
    [
        "lie/se2.py",  # defines kernels (jit, jit_inline)
        "plants/mujoco/kernels.py",  # defines kernels with numba.njit directly
        "lie/jit.py",  # the decorators' options
    ],
)
def test_editing_a_kernel_module_changes_the_kernel_hash(tree, module):
    kernels = kernel_source_hash(tree)
    append(tree / module, "\n# edited\n")
    assert kernel_source_hash(tree) != kernels


@pytest.mark.parametrize(
    ("module", "importer"),
    [
        # CMD and the controllers' signatures, imported by the kernels of control.tf and sim
        ("control/base.py", "snakectl.control.tf.continuous"),
        # the measurement's layout (M_G, STATE_SIZE...), frozen into the plants' kernels
        ("plants/base.py", "snakectl.plants.kinematic"),
    ],
)
def test_editing_a_module_a_kernel_module_imports_changes_the_kernel_hash(tree, module, importer):
    modules = kernel_modules(tree)
    name = "snakectl." + module.removesuffix(".py").replace("/", ".")
    assert modules[importer] is True and modules[name] is False  # imported, defines no kernel
    kernels = kernel_source_hash(tree)
    append(tree / module, "\nX = 1\n")
    assert kernel_source_hash(tree) != kernels


def test_a_module_that_starts_defining_a_kernel_joins_the_hash(tree):
    probe = tree / "control" / "_probe_kernel.py"
    probe.write_text("from snakectl.lie.jit import jit\n\n\n@jit\ndef f(x):\n    return x\n")
    kernels = kernel_source_hash(tree)
    assert kernel_modules(tree)["snakectl.control._probe_kernel"] is True
    append(probe, "\n# edited\n")
    assert kernel_source_hash(tree) != kernels


@pytest.mark.parametrize(
    "source",
    [
        "import numba\n\n\n@numba.njit\ndef f(x):\n    return x\n",
        "import numba as nb\n\nf = nb.vectorize(lambda x: x)\n",
        "from numba import cfunc\n",
        "from numba.experimental import jitclass\n",
        "def later():\n    from ..lie import jit\n",  # relative, inside a function
        "import snakectl.lie.jit\n",
    ],
)
def test_the_parse_finds_kernels_however_they_are_written(tree, source):
    (tree / "control" / "_probe_kernel.py").write_text(source)
    assert kernel_modules(tree)["snakectl.control._probe_kernel"] is True


def test_a_module_that_only_mentions_numba_defines_no_kernel(tree):
    (tree / "control" / "_probe_plain.py").write_text(
        '"""Not a numba kernel: no jit here."""\n\nfrom numba import types\n\nT = types.float64\n'
    )
    assert "snakectl.control._probe_plain" not in kernel_modules(tree)


def test_the_imports_of_a_kernel_module_join_the_hash_transitively(tree):
    (tree / "control" / "_probe_plain.py").write_text("K = 2.0\n")
    (tree / "control" / "_probe_middle.py").write_text(
        "import importlib\n\nP = importlib.import_module('snakectl.control._probe_plain')\n"
    )
    (tree / "control" / "_probe_kernel.py").write_text(
        "from snakectl.lie.jit import jit\n\n\ndef g():\n    from . import _probe_middle\n"
    )
    assert kernel_modules(tree)["snakectl.control._probe_plain"] is False
    kernels = kernel_source_hash(tree)
    (tree / "control" / "_probe_plain.py").write_text("K = 3.0\n")
    assert kernel_source_hash(tree) != kernels


def test_a_file_that_does_not_parse_is_hashed_and_fails_nothing(tree):
    kernels = kernel_source_hash(tree)
    (tree / "control" / "_probe_broken.py").write_text("from numba import njit\ndef (:\n")
    assert kernel_source_hash(tree) != kernels


def folders(root, names_ages):
    """Folders under root with modification times ``age`` seconds ago."""
    now = 1.7e9
    for name, age in names_ages:
        (root / name).mkdir()
        os.utime(root / name, (now - age, now - age))


def test_pruning_keeps_the_newest_and_the_current_and_nothing_else_is_touched(tmp_path):
    root = tmp_path / "snakectl"
    root.mkdir()
    folders(root, [("numba-aa01", 10), ("numba-aa02", 20), ("numba-aa03", 30), ("numba-aa04", 40)])
    folders(root, [("numba-old", 1), ("numba-AB12", 1), ("other", 50), ("numba-aa05x", 50)])
    (root / "numba-ff").write_text("a file, not a folder")
    (root / "notes.txt").write_text("{}")
    (tmp_path / "elsewhere").mkdir()
    (root / "numba-ee").symlink_to(tmp_path / "elsewhere")
    current = root / "numba-cc00"  # the oldest of all, yet kept: it is the one in use
    folders(root, [(current.name, 1000)])

    removed = prune_caches(current, keep=3, grace=0.0)

    assert sorted(p.name for p in removed) == ["numba-aa03", "numba-aa04"]
    assert sorted(p.name for p in root.iterdir()) == [
        "notes.txt",
        "numba-AB12",
        "numba-aa01",
        "numba-aa02",
        "numba-aa05x",
        "numba-cc00",
        "numba-ee",
        "numba-ff",
        "numba-old",
        "other",
    ]
    assert (tmp_path / "elsewhere").is_dir()
    assert current.stat().st_mtime > 1.7e9  # marked as used now


def test_pruning_makes_the_current_folder_and_never_fails(tmp_path, monkeypatch):
    current = tmp_path / "cache" / "snakectl" / "numba-0123"
    assert prune_caches(current) == [] and current.is_dir()
    folders(current.parent, [(f"numba-{i:04x}", 100 + i) for i in range(5)])

    def refuse(path, *args, **kwargs):
        raise PermissionError(13, "in use", str(path))

    monkeypatch.setattr(shutil, "rmtree", refuse)
    assert prune_caches(current, keep=1, grace=0.0) == []  # nothing removable: no error
    monkeypatch.undo()
    assert len(prune_caches(current, keep=1, grace=0.0)) == 5
    assert [p.name for p in current.parent.iterdir()] == ["numba-0123"]
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert prune_caches(blocked / "numba-0123") == []  # its parent is a file: no folder, no error


def test_pruning_spares_a_folder_used_within_the_grace_period(tmp_path):
    root = tmp_path / "snakectl"
    root.mkdir()
    folders(root, [("numba-01", 10), ("numba-02", 20)])
    (root / "numba-03").mkdir()  # used a minute ago, by another process: kept, though not by rank
    os.utime(root / "numba-03", (time.time() - 60, time.time() - 60))
    removed = prune_caches(root / "numba-04", keep=1, grace=3600.0)
    assert sorted(p.name for p in removed) == ["numba-01", "numba-02"]
    assert sorted(p.name for p in root.iterdir()) == ["numba-03", "numba-04"]
