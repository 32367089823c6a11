"""Documentation that cannot rot: the site builds strictly, its API reference lists every exported
name with a numpydoc docstring, and the quickstart notebook executes."""

import enum
import inspect
import logging
import os
import re
import subprocess
import sys

import pytest

import snakectl

from conftest import ROOT

API_PAGE = ROOT / "docs" / "api.md"
NOTEBOOK = ROOT / "docs" / "quickstart.ipynb"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "--config-file",
            str(ROOT / "mkdocs.yml"),
            "-d",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    return proc, out


def _path(name: str) -> str:
    """Where an exported name is defined, as the API reference names it."""
    return f"{snakectl._PUBLIC[name]}.{name}"


@pytest.mark.full
def test_the_site_builds_with_strict_checks(site):
    proc, out = site
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "WARNING" not in proc.stderr, proc.stderr[-3000:]
    for page in ("index", "python", "mathematics", "physics", "scenario-files", "study-files", "api"):
        assert (out / page / "index.html").is_file() if page != "index" else (out / "index.html").is_file()


@pytest.mark.full
def test_the_api_reference_lists_every_exported_name(site):
    proc, out = site
    assert proc.returncode == 0, proc.stderr[-3000:]
    page = API_PAGE.read_text()
    html = (out / "api" / "index.html").read_text()
    missing_md = [n for n in snakectl.__all__ if f"::: {_path(n)}\n" not in page]
    assert not missing_md, f"docs/api.md has no entry for {missing_md}"
    missing_html = [n for n in snakectl.__all__ if f'id="{_path(n)}"' not in html]
    assert not missing_html, f"the built reference does not show {missing_html}"
    # numpydoc's Sphinx roles become code spans (docs/griffe_sphinx_roles.py), never raw text
    raw = re.findall(r":(?:func|meth|class|mod|attr|data|exc|obj):", html)
    assert not raw, f"{len(raw)} Sphinx roles shown as written in the API reference"
    # and nothing listed that the package does not export
    listed = {line[4:].strip() for line in page.splitlines() if line.startswith("::: ")}
    assert listed == {_path(n) for n in snakectl.__all__}


def _documented(docstring: str) -> dict[str, list[str]]:
    """Names per numpydoc section (griffe's numpy parser, as the site uses it)."""
    import griffe

    logging.getLogger("griffe").setLevel(logging.ERROR)
    out: dict[str, list[str]] = {}
    for section in griffe.Docstring(docstring, parser="numpy").parse():
        kind = section.kind.value
        if isinstance(section.value, list):
            names = [
                n.strip().lstrip("*") for item in section.value for n in getattr(item, "name", "").split(",")
            ]
            out.setdefault(kind, []).extend(names)
        else:
            out.setdefault(kind, [])
    return out


def _signature(obj):
    # protocols and enums have synthetic constructors; their interface is their methods
    if inspect.isclass(obj) and (getattr(obj, "_is_protocol", False) or issubclass(obj, enum.Enum)):
        return None
    try:
        return inspect.signature(obj)
    except (TypeError, ValueError):
        return None


@pytest.mark.parametrize("name", snakectl.__all__)
def test_every_exported_name_has_a_numpydoc_docstring(name):
    obj = getattr(snakectl, name)
    doc = inspect.getdoc(obj) if (inspect.isclass(obj) or callable(obj)) else None
    if doc is None:  # a constant: its documentation is the comment the reference shows
        assert f"::: {_path(name)}" in API_PAGE.read_text()
        return
    summary = doc.strip().splitlines()[0]
    assert summary and summary[0].isupper(), f"{name}: the docstring starts with a one-line summary"
    sections = _documented(doc)
    sig = _signature(obj)
    if sig is None:
        return
    params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
    documented = set(sections.get("parameters", [])) | set(sections.get("other parameters", []))
    if inspect.isclass(obj):
        documented |= set(sections.get("attributes", []))  # dataclasses document fields as attributes
    missing = [p.name for p in params if p.name not in documented]
    assert not missing, f"{name}: parameters not in its numpydoc Parameters section: {missing}"
    if not inspect.isclass(obj) and sig.return_annotation not in (None, "None", inspect.Signature.empty):
        assert "returns" in sections, f"{name}: a function that returns has a Returns section"


@pytest.mark.full
def test_the_quickstart_notebook_executes(tmp_path):
    import nbformat
    from nbclient import NotebookClient

    # the notebook runs in a folder of the user's: it names the shipped scenarios
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit it without outputs"
    NotebookClient(
        nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    kinds = [o.output_type for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert "error" not in kinds
    images = [
        o for c in nb.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})
    ]
    # the run's three figures, the comparison's four and the notebook's own three plots
    assert len(images) >= 10, len(images)
    iframes = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if "<iframe" in o.get("data", {}).get("text/html", "")
    ]
    assert len(iframes) == 1 and 'src="http://127.0.0.1:' in iframes[0]["data"]["text/html"]
    assert (tmp_path / "runs" / "quickstart" / "study-k_g" / "results.parquet").is_file()


def _resolve(dotted: str) -> bool:
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            fields = getattr(obj, "model_fields", {}) if inspect.isclass(obj) else {}
            if attr in fields:  # a pydantic settings field
                return attr == parts[-1]
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_every_snakectl_name_the_pages_cite_exists():
    """A page that names `snakectl.x.y` names something that is there (renames break the test)."""
    cited = {}
    for page in sorted((ROOT / "docs").glob("*.md")):
        for m in re.finditer(r"`(snakectl(?:\.[A-Za-z_]\w*)+)(?:\([^`]*\))?`", page.read_text()):
            cited.setdefault(m.group(1), page.name)
    assert len(cited) > 30
    missing = {name: page for name, page in cited.items() if not _resolve(name)}
    assert not missing, missing


def test_every_repository_file_the_pages_cite_exists():
    """`snakectl/scenarios/x.yaml`, `tests/test_y.py`, ... named in the pages and READMEs are there."""
    pages = [*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]
    pages += [ROOT / "snakectl" / "scenarios" / "README.md", ROOT / "snakectl" / "studies" / "README.md"]
    pages += [ROOT / "snakectl" / "plants" / "mujoco" / "models" / "README.md"]
    pattern = r"`((?:tests|snakectl|scripts|docs)/[\w./-]+?)(?::\d+)?`"
    cited = {m.group(1): p.name for p in pages for m in re.finditer(pattern, p.read_text())}
    cited.pop("snakectl/Tracking-v0", None)  # the Gymnasium id, not a file
    assert len(cited) > 20
    missing = {path: page for path, page in cited.items() if not (ROOT / path).exists()}
    assert not missing, missing
