"""A griffe extension for the API reference: the Sphinx roles of the docstrings as code spans.

The docstrings cite other objects as ``:func:`load_scenario``` or ``:class:`~snakectl.Run```
(numpydoc's way); mkdocstrings renders Markdown, where those would show as written. This turns
each into `` `load_scenario` `` (the last part with ``~``), before the docstrings are parsed.
"""

from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:func|meth|class|mod|attr|data|exc|obj|const):`(~?)([^`<]+?)(?:\s*<[^>]*>)?`")


def _code(match: re.Match) -> str:
    target = match.group(2).strip()
    return f"`{target.rsplit('.', 1)[-1] if match.group(1) else target}`"


class SphinxRoles(griffe.Extension):
    """Rewrite the roles of every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(_code, obj.docstring.value)
