"""The key table of ``snakectl/studies/README.md``, generated from the study schema.

The rows come from :class:`snakectl.study.spec.StudySpec`'s fields and docstrings, as the
scenario's table does (:mod:`snakectl.io.schema_doc`); ``tests/test_study_points.py`` fails when
the table is stale.

Usage: ``python -m snakectl.study.schema_doc [--write | --check] [README]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from snakectl.io import schema_doc
from snakectl.study.spec import StudySpec

BEGIN = schema_doc.marker("snakectl.study.schema_doc")
README = Path(__file__).resolve().parents[1] / "studies" / "README.md"


def key_table() -> str:
    """The markdown table of every key of a study file."""
    return schema_doc.key_table(StudySpec)


def render(readme_text: str) -> str:
    """The README with its study key table replaced by the generated one."""
    return schema_doc.render(readme_text, key_table(), BEGIN)


def main(argv=None) -> int:
    """Print, rewrite (``--write``) or check (``--check``) the study key table."""
    return schema_doc.main(argv, README, key_table, BEGIN, "study")


if __name__ == "__main__":
    sys.exit(main())
