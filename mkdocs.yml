# The documentation site: `mkdocs serve` (binds 127.0.0.1:8000) or `mkdocs build --strict`
# (tests/test_docs.py builds it on every test run, so a broken page, link or reference fails CI).
site_name: snakectl
site_description: >-
  Transverse-function feedback control of a three-segment wheeled snake: controller, kinematic
  and MuJoCo plants, non-slip validation, studies.
docs_dir: docs
exclude_docs: |
  griffe_sphinx_roles.py
dev_addr: 127.0.0.1:8000
# every broken link, anchor or page left out of the nav is a warning, and --strict fails on it
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  font: false  # the system's fonts: the site asks no font server for them
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
nav:
  - Getting started: index.md
  - Using snakectl:
      - Running scenarios: running.md
      - Scenario files: scenario-files.md
      - Studies: studies.md
      - Study files: study-files.md
      - The Python API: python.md
      - An RL environment: environment.md
  - Results:
      - The paper's scenario: paper.md
      - Contact physics and its validation: physics.md
      - Performance: performance.md
  - Theory:
      - The mathematics: mathematics.md
  - Developers:
      - Extending snakectl: extending.md
      - Layout: layout.md
  - API reference: api.md
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
# the equations are typeset in the reader's browser by MathJax, from its CDN (offline, the page
# shows their TeX source)
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            extensions:
              - docs/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
            heading_level: 2
