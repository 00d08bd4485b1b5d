# The documentation site (nox -s docs: mkdocs build --strict, into site/).
# MkDocs + Material + mkdocstrings (numpy docstring style), as diffrax does, rather than Sphinx:
# the pages are the Markdown the README held, with generated Markdown tables written into them by
# benchmarks/ (see benchmarks/doc_blocks.py) and doctested by pytest as they stand; mkdocstrings'
# Python handler (griffe) reads the numpy-style docstrings from the source, so the API pages build
# without importing the package or compiling its numba kernels. docs/index.md says the same.
site_name: coverage-ctrl
site_description: Verify and benchmark coverage controllers for robot swarms
docs_dir: docs
site_dir: site
use_directory_urls: false  # the built pages open from file:// as well as from a server
exclude_docs: |
  __init__.py
  conftest.py
  griffe_rst.py
  __pycache__/
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    scheme: default
    primary: indigo

extra_css:
  - stylesheets/extra.css

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Controllers and the contract: controllers.md
  - Verifying a controller: verification.md
  - The claims ledger: ledger.md
  - Geometry that is never silently wrong: geometry.md
  - Two simulation loops: simulation.md
  - Benchmarks and sweeps: benchmarks.md
  - Command line and exit codes: cli.md
  - API reference:
      - The flat namespace: api/index.md
      - coverage_ctrl.geometry: api/geometry.md
      - coverage_ctrl.control: api/control.md
      - coverage_ctrl.simulation: api/simulation.md
      - coverage_ctrl.analysis: api/analysis.md
      - coverage_ctrl.verification: api/verification.md
      - coverage_ctrl.paper: api/paper.md
      - coverage_ctrl.apps: api/apps.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true  # a missing included file fails the build

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_rst.py:RestructuredTextBits  # Sphinx roles and simple tables, as Markdown
            docstring_style: numpy
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_signature_annotations: false
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            heading_level: 2
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            filters: ["!^_[^_]"]
