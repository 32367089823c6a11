"""Digests of the package's own sources.

Two digests, for two questions:

* :func:`source_hash` (every file, by default): a run's summary records it
  (``versions.snakectl_sources``), so that a study resumes only on results the same code computed.
* :func:`kernel_source_hash`: the sources that can change a compiled kernel, which name the numba
  cache (:mod:`snakectl.lie.jit`). numba freezes a kernel's global values and links (or inlines)
  the kernels it calls when it compiles it, yet invalidates its cache only when the kernel's *own*
  file changes. The digest therefore covers every module that defines a kernel (found by parsing
  the sources, :func:`kernel_modules`) and, transitively, every package module that one of them
  imports, since a kernel can read a value or call a function only through a name its module
  imports. A pure-Python module that no kernel module imports (a new controller, the analysis,
  the I/O, the command line) does not change it, so editing one recompiles nothing.

A process parses the files that matter once (about 0.1 s: only files that mention numba, the
package's decorators or an import are parsed).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import os
from collections.abc import Iterator
from pathlib import Path

#: The package's import name (the folder :func:`package_root` holds).
PACKAGE = __name__.partition(".")[0]
#: The module that holds the package's decorators (:data:`snakectl.lie.jit.jit`...).
JIT_MODULE = f"{PACKAGE}.lie.jit"
#: Names that compile a function, in numba (decorators, class and overload factories) or in
#: :data:`JIT_MODULE`: a module that imports one of them, or takes one as an attribute of numba
#: or of :data:`JIT_MODULE`, defines kernels.
KERNEL_DECORATORS = frozenset(
    {
        "jit",
        "njit",
        "jit_inline",
        "jit_signature",
        "generated_jit",
        "cfunc",
        "vectorize",
        "guvectorize",
        "stencil",
        "jit_module",
        "jitclass",
        "overload",
        "overload_method",
        "overload_attribute",
        "overload_classmethod",
        "register_jitable",
        "intrinsic",
    }
)
#: A file without one of these words binds no decorator (so defines no kernel), and one without
#: these or ``import`` imports nothing: neither is parsed.
_KERNEL_WORDS = (b"numba", b"jit")
_IMPORT_WORDS = (b"import",)


def package_root() -> Path:
    """The folder of the installed package (``.../snakectl``)."""
    return Path(__file__).resolve().parents[1]


def user_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/snakectl`` (``~/.cache/snakectl`` when it is not set): the package's
    cache folder, which holds the numba caches (``numba-<hash>``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / PACKAGE


def source_hash(layers: tuple[str, ...] | None = None, root: Path | None = None) -> str:
    """SHA-256 (hex, 16 digits) of the sources of the package's ``layers`` (None: every file).

    Parameters
    ----------
    layers : tuple of str, optional
        First-level sub-packages to hash (``("core", "lie")``); None hashes every ``.py`` file.
    root : Path, optional
        The package folder (default: the installed package's, :func:`package_root`).

    Returns
    -------
    str
        The digest. Every file's path relative to ``root`` and bytes, in sorted order: runs
        recorded before the cache's digest became :func:`kernel_source_hash` have the same one.
    """
    h = hashlib.sha256()
    root = package_root() if root is None else Path(root)
    dirs = [root] if layers is None else [root / layer for layer in layers]
    for p in sorted(q for d in dirs for q in d.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def kernel_source_hash(root: Path | None = None) -> str:
    """SHA-256 (hex, 16 digits) of the sources that can change a compiled kernel.

    Those of :func:`kernel_modules`, each as its path relative to the package folder (with ``/``),
    its length and its bytes, in sorted order of the paths.

    Parameters
    ----------
    root : Path, optional
        The package folder. None: the installed package, computed once per process (the digest
        names the cache of the code this process imported, even if its files are edited while it
        runs).

    Returns
    -------
    str
        The digest.
    """
    if root is None:
        return _installed_kernel_hash()
    return _kernel_hash(_Scan(Path(root)))


def kernel_modules(root: Path | None = None) -> dict[str, bool]:
    """The modules whose sources name the numba cache (:func:`kernel_source_hash`).

    Parameters
    ----------
    root : Path, optional
        As for :func:`kernel_source_hash` (here, None scans the installed package again).

    Returns
    -------
    dict of str to bool
        Every module (dotted name, ``snakectl.lie.se2``) that defines a kernel (True) or is
        imported, directly or through other package modules, by one that does (False), in
        sorted order of the names.
    """
    return _Scan(package_root() if root is None else Path(root)).closure()


@functools.cache
def _installed_kernel_hash() -> str:
    return _kernel_hash(_Scan(package_root()))


def _kernel_hash(scan: _Scan) -> str:
    h = hashlib.sha256()
    for rel in sorted(scan.files[m][0] for m in scan.closure()):
        data = scan.files_bytes[rel]
        # the lengths delimit path and bytes: no two trees give the same stream
        h.update(f"{rel}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()[:16]


class _Scan:
    """The package's files and, on demand, what each defines and imports."""

    def __init__(self, root: Path):
        self.root = root
        #: module name -> (path relative to root with '/', is a package's __init__)
        self.files: dict[str, tuple[str, bool]] = {}
        self.files_bytes: dict[str, bytes] = {}
        for rel in _python_files(str(root)):
            parts = [PACKAGE, *rel[: -len(".py")].split("/")]
            package = parts[-1] == "__init__"
            if package:
                parts.pop()
            try:
                with open(os.path.join(root, rel), "rb") as f:
                    self.files_bytes[rel] = f.read()
            except FileNotFoundError:  # removed since it was listed: it cannot be imported
                continue
            self.files[".".join(parts)] = (rel, package)
        self._entries: dict[str, list] = {}

    def closure(self) -> dict[str, bool]:
        """Kernel-defining modules (True) and the package modules they import, transitively."""
        defining = [m for m in self.files if self._defines(m)]
        seen = dict.fromkeys(defining, True)
        todo = list(defining)
        while todo:
            for target in self._targets(todo.pop()):
                if target not in seen:
                    seen[target] = False
                    todo.append(target)
        return dict(sorted(seen.items()))

    def _defines(self, module: str) -> bool:
        # a file without these words can bind no decorator: not parsed unless a kernel needs it
        data = self.files_bytes[self.files[module][0]]
        return any(w in data for w in _KERNEL_WORDS) and self._entry(module)[0]

    def _targets(self, module: str) -> Iterator[str]:
        """The package modules an import of ``module`` binds a name from."""
        for target, names in self._entry(module)[1]:
            if not names:  # `import a.b.c`: a.b.c, or its nearest enclosing module
                yield from self._existing(target)
            for name in names:  # `from a import b`: the sub-module a.b if there is one, else a
                sub = f"{target}.{name}"
                yield from [sub] if sub in self.files else self._existing(target)

    def _existing(self, dotted: str) -> list[str]:
        parts = dotted.split(".")
        while parts and ".".join(parts) not in self.files:
            parts.pop()
        return [".".join(parts)] if parts else []

    def _entry(self, module: str) -> list:
        """``[defines a kernel, [[module, [names]], ...]]`` (:func:`_scan_source`) of a module."""
        if module not in self._entries:
            rel, package = self.files[module]
            self._entries[module] = _scan_source(self.files_bytes[rel], module, package)
        return self._entries[module]


def _python_files(root: str, prefix: str = "") -> Iterator[str]:
    """The ``.py`` files under ``root`` (paths relative to it, with ``/``; links to folders not
    followed), with ``os.scandir``, which is some 5 times faster than ``Path.rglob`` here."""
    try:
        with os.scandir(os.path.join(root, prefix)) as it:
            entries = sorted(it, key=lambda e: e.name)
    except FileNotFoundError:  # removed since its parent was listed
        return
    for e in entries:
        if e.name.endswith(".py") and e.is_file():
            yield prefix + e.name
    for e in entries:
        if e.is_dir(follow_symlinks=False) and e.name != "__pycache__":
            yield from _python_files(root, prefix + e.name + "/")


def _scan_source(data: bytes, module: str, package: bool) -> list:
    """``[defines a kernel, [[module, [names]], ...]]`` for one file's bytes.

    The imports are those of package modules anywhere in the file (in functions, under
    ``TYPE_CHECKING``, relative ones resolved, ``importlib.import_module`` of a literal name), as
    ``[module, []]`` for ``import module`` and ``[module, [name, ...]]`` for ``from module import
    name, ...``.
    """
    if not any(w in data for w in _KERNEL_WORDS + _IMPORT_WORDS):
        return [False, []]
    try:
        tree = ast.parse(data)
    except (SyntaxError, ValueError):
        # It cannot be imported, so it compiles nothing; its bytes name the cache (it counts as
        # defining kernels) so that fixing it cannot go unnoticed.
        return [True, []]
    here = module if package else module.rpartition(".")[0]
    imports: list[list] = []
    aliases = {"numba"}  # local names of numba, its sub-modules and JIT_MODULE
    roots: set[str] = set()  # names whose attribute is a decorator (`numba.njit`: numba)
    defines = False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == PACKAGE:
                    imports.append([a.name, []])
                defines = defines or a.name == JIT_MODULE
                if _is_compiler(a.name):
                    aliases.add(a.asname or a.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            target = _absolute(node.module, node.level, here)
            names = [a.name for a in node.names]
            if target.split(".")[0] == PACKAGE:
                imports.append([target, names])
            if _is_compiler(target):
                defines = defines or any(n in KERNEL_DECORATORS or n == "*" for n in names)
                aliases.update(a.asname or a.name for a in node.names)  # sub-modules among them
            for a in node.names:  # `from snakectl.lie import jit`
                if f"{target}.{a.name}" == JIT_MODULE:
                    defines = True
                    aliases.add(a.asname or a.name)
        elif isinstance(node, ast.Attribute) and node.attr in KERNEL_DECORATORS:
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name):
                roots.add(base.id)
        elif isinstance(node, ast.Call) and node.args and _is_import_call(node.func):
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                if arg.value.split(".")[0] == PACKAGE:
                    imports.append([arg.value, []])
    # decided after the walk, which may meet `numba.njit` before the `import numba` it needs
    return [defines or bool(roots & aliases), imports]


def _is_compiler(module: str) -> bool:
    """Whether ``module`` is numba (or one of its sub-modules) or :data:`JIT_MODULE`."""
    return module == "numba" or module.startswith("numba.") or module == JIT_MODULE


def _absolute(module: str | None, level: int, here: str) -> str:
    """The absolute name of ``from <level dots><module> import ...`` in the package ``here``."""
    if not level:
        return module or ""
    parts = here.split(".")
    base = parts[: len(parts) - (level - 1)] if level - 1 < len(parts) else []
    return ".".join([*base, module] if module else base)


def _is_import_call(func: ast.expr) -> bool:
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    return name in ("import_module", "__import__")


__all__ = [
    "JIT_MODULE",
    "KERNEL_DECORATORS",
    "PACKAGE",
    "kernel_modules",
    "kernel_source_hash",
    "package_root",
    "source_hash",
    "user_cache_dir",
]
