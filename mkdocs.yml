# The documentation site: `mkdocs build --strict` (tests/test_docs_site.py builds it in CI).
site_name: slidesim
site_description: Landslides from geological cross-sections with Non-Smooth Contact Dynamics (2D, Moreau-Jean)
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
# Pages may only link to pages, figures and anchors inside docs/; paths elsewhere in the
# repository (cases/, calibration/, slidesim/) are written in code font, not as links.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  gen_case_schema.py
plugins:
  - search
  - mkdocs-jupyter:
      execute: false  # the notebook is committed with its outputs (tests/test_notebook.py)
      cache: false
      include: ["notebooks/*.ipynb"]
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
nav:
  - Home: index.md
  - Getting started:
      - A first slope: getting-started.md
      - Sections from QGIS and CAD: sections.md
      - The command line: cli.md
      - Case file schema: case-schema.md
  - Building a slope:
      - Scenes: scene.md
      - Preparation: preparation.md
      - Loads and triggers: loads.md
  - The engine:
      - NSCD engine: engine.md
      - Python API: api.md
      - Architecture: architecture.md
  - Calibration:
      - Laboratory tests: labtests.md
      - Calibration tables: calibration.md
  - Checks:
      - Verification: verification.md
      - Benchmarks: benchmarks.md
      - Peers' table (generated): figures/benchmarks/peers_column.md
  - Results:
      - Jiufengershan case: jiufengershan.md
      - Ensembles and studies: ensembles.md
      - Outputs: outputs.md
      - ParaView: paraview.md
      - Case-study notebook: notebooks/jiufengershan.ipynb
