# The manual and the API reference: `make docs` = `mkdocs build --strict` into site/.
# The API pages are generated from the numpy-style docstrings by mkdocstrings (griffe);
# private names are filtered out and no source is shown, so the strict build depends on
# the public docstrings only.
site_name: Tasrobot Twin
site_description: MuJoCo digital twin and identification workbench for Tasrobot0 (R. H. Y. Lam, 1987)
docs_dir: docs
site_dir: site
strict: true
# links written for the repository (../models/README.md, docs/x.md from README.md) made
# links of the site; README.md, CHANGELOG.md and models/README.md become pages under repo/
hooks:
  - docs/hooks/repo_links.py
exclude_docs: |
  hooks/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy

validation:
  nav:
    omitted_files: info
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            filters: ["!^_"]
            show_source: false
            show_submodules: true
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            show_if_no_docstring: false

nav:
  - Home: index.md
  - Getting started:
      - The main job and its views: demo.md
      - The tasrobot command: commands.md
  - Workflows:
      - Identification: identification.md
      - Compensator design: design.md
      - Teach and replay: teach-and-replay.md
      - Calibration: calibration.md
      - The reproduction report: fidelity.md
      - Sweeps: sweeps.md
      - Digital control: control.md
      - Live viewer and keyboard pendant: live.md
  - The thesis and the project:
      - Thesis errata: thesis-errata.md
      - Decisions: decisions.md
      - The model (MJCF): repo/models/README.md
      - Changelog: repo/CHANGELOG.md
  - Measurements (generated):
      - The joints: measurements/joints.md
      - Identification: measurements/identification.md
      - Step tests: measurements/steps.md
      - Design: measurements/design.md
      - Teach and replay: measurements/replay.md
      - Calibration: measurements/calibration.md
      - Benchmark: measurements/bench.md
      - Test suite: measurements/suite.md
      - Digital control: measurements/control.md
      - Fresh-data fits: measurements/fresh_fit.md
      - The thesis reproduced: measurements/fidelity.md
      - Profiles: measurements/profiles.md
      - Coverage on altered plants: measurements/coverage.md
      - Structures chosen: measurements/structures.md
      - Calibration time: measurements/calibration_time.md
  - More:
      - Notebooks: notebooks.md
      - Performance: performance.md
      - Known limitations: limitations.md
      - Development: development.md
  - API reference:
      - thesis: api/thesis.md
      - records: api/records.md
      - files: api/files.md
      - parallel: api/parallel.md
      - twin: api/twin.md
      - lab: api/lab.md
      - viz: api/viz.md
      - identification: api/identification.md
      - controllers: api/controllers.md
      - calibration: api/calibration.md
      - sweep: api/sweep.md
      - tasrobot: api/tasrobot.md
