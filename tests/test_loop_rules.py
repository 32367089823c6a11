"""The closed loop's rules exist once: one stop-status vocabulary for every kernel, kernels with
few (structured) parameters, and short functions in the loops and the plants."""

import ast
import re

from snakectl.core.stop import Status

from conftest import ROOT

PACKAGE = ROOT / "snakectl"


def _functions(folder):
    for path in sorted((PACKAGE / folder).rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef):
                yield path.relative_to(PACKAGE).as_posix(), node


def _is_kernel(node) -> bool:
    names = {ast.unparse(d).split("(")[0] for d in node.decorator_list}
    return bool(names & {"jit", "jit_inline", "jit_signature", "_nj", "numba.njit", "njit"})


def test_no_kernel_takes_more_than_ten_parameters():
    wide = [
        f"{p}:{n.name} ({len(n.args.args)})"
        for folder in ("sim", "plants", "control", "kinematics", "lie")
        for p, n in _functions(folder)
        if _is_kernel(n) and len(n.args.args) > 10
    ]
    assert not wide, wide


def test_functions_of_the_loops_and_plants_are_short():
    long = {
        (p, n.name)
        for folder in ("sim", "plants")
        for p, n in _functions(folder)
        if n.end_lineno - n.lineno + 1 > 100
    }
    assert not long, sorted(long)


def test_one_stop_status_enum():
    """No module defines status codes of its own beside :class:`snakectl.core.stop.Status`."""
    names = "|".join(m.name for m in Status)
    pattern = re.compile(rf"^\s*_?(?:{names}|NEAR_SINGULAR|NON_FINITE|OK)\b[^=\n]*=\s*\d", re.M)
    tuples = re.compile(r"^\s*_?OK\s*,", re.M)
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "stop.py" and path.parent.name == "core":
            continue
        text = path.read_text()
        if pattern.search(text) or tuples.search(text):
            found.append(path.relative_to(PACKAGE).as_posix())
    assert not found, found
    assert len({m.value for m in Status}) == len(Status)


def test_a_kernel_called_from_python_through_its_entry_point_gives_the_dispatchers_result():
    """The hold kernels are called from Python through their compiled entry point (no typing of
    the loop's record at every call): the same overload as the dispatcher's, and a kernel with
    more than one overload (or a plain function) is returned as it is."""
    import numba
    import numpy as np
    from numba import types

    from snakectl.lie.jit import entry_point, jit_signature

    @jit_signature(types.float64(types.float64[::1], types.int64))
    def scaled_sum(x, k):
        return k * x.sum()

    x = np.arange(5.0)
    fast = entry_point(scaled_sum)
    assert fast is not scaled_sum and fast(x, 3) == scaled_sum(x, 3) == 30.0

    @numba.njit
    def lazy(x):
        return x + 1.0

    assert entry_point(lazy) is lazy  # no overload yet: the dispatcher compiles on demand
    plain = lambda x: x  # noqa: E731
    assert entry_point(plain) is plain
