"""Errors that reach the user as one paragraph and exit status 2, never as a traceback."""

from __future__ import annotations


class ScenarioError(Exception):
    """A scenario that cannot be run as written.

    Parameters
    ----------
    path : str
        The scenario file.
    key : str or None
        Dotted key path inside the file (``"controller.k_g"``), or None for the whole file.
    problem : str
        What is wrong.
    fix : str
        What to do about it.
    """

    def __init__(self, path: str, key: str | None, problem: str, fix: str):
        self.path = str(path)
        self.key = key
        self.problem = problem
        self.fix = fix
        super().__init__(self.message)

    @property
    def message(self) -> str:
        where = f"{self.path}" + (f", key '{self.key}'" if self.key else "")
        return f"error in {where}: {self.problem} Fix: {self.fix}"


__all__ = ["ScenarioError"]
