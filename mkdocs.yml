# The documentation site: `.venv/bin/mkdocs serve` (local), `.venv/bin/mkdocs build --strict` (make test).
site_name: The QGV digital twin
site_description: A physics-based MuJoCo twin of a team of Quanser QGV robots and their lab, with the thesis's cooperative and fault-tolerant controllers
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    primary: indigo
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2
            docstring_style: null
# the pages generated from the code: the command line, the scenario schema, the README as the home page
hooks:
  - tools/docs_hooks.py
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started: getting_started.md
  - Running experiments:
      - Experiments: experiments.md
      - Scenario files: scenario_files.md
      - Videos: video.md
      - The fire mission: fire_mission.md
      - Faults on any robot: fault_space.md
  - Campaigns: sweep.md
  - Your controller: plugins.md
  - Your ground station:
      - Against the twin (twin serve): serve.md
      - The ground-station contract: ground_station.md
  - Sim-to-real:
      - Real logs in, the gap, the calibration: sim_to_real.md
      - Identification intervals, tested: identify_coverage.md
  - The live twin: shadow.md
  - The models:
      - The QGV (model card): models/qgv.md
      - The UAV (model card): models/uav.md
      - Parameters: parameters.md
  - Reference:
      - Command line: reference/cli.md
      - Scenario schema: reference/scenario_schema.md
      - Ground-station contract (API): reference/contract.md
      - Run directory and logs: logs.md
      - Metrics: metrics.md
      - Conventions: conventions.md
      - Decisions: decisions.md
      - Measured results: results.md
      - Speed and scale: bench.md
      - Repository layout: layout.md
