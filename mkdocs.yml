# Documentation site: `mkdocs build --strict` (CI) or `mkdocs serve`; needs the `docs` extra.
site_name: rip_opt
site_description: Reactive informative planning for mobile manipulation under LTL tasks and uncertainty
repo_name: rip_opt
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _hooks/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
theme:
  name: material
  font: false  # system fonts: the site loads nothing from elsewhere, so it works offline
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    primary: deep orange
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.arithmatex:
      generic: true
hooks:
  - docs/_hooks/scenarios.py
  - docs/_hooks/mathjax.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            members_order: source
            heading_level: 3
            show_signature_annotations: true
            separate_signature: true
            line_length: 72
            signature_crossrefs: true
            merge_init_into_class: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - Architecture: concepts/architecture.md
      - Models: concepts/models.md
      - The agent and the worlds: concepts/agent-and-worlds.md
      - Symbolic controller: concepts/symbolic-controller.md
      - Informative planning: concepts/informative-planning.md
      - Reactive control: concepts/reactive-control.md
      - Missions, scenarios and studies: concepts/missions.md
      - Teams: concepts/teams.md
  # The hook lists one page per built-in scenario here (rip_opt.builtin_scenarios()).
  - Scenarios:
      - scenarios/index.md
  - How-tos:
      - Write a scenario TOML: howto/scenario-toml.md
      - Write a task with safety parts: howto/safety-task.md
      - Run a sweep on a Dask cluster: howto/dask-sweep.md
      - Compare solvers: howto/compare-solvers.md
      - View a run (HTML, Foxglove): howto/view-a-run.md
  - API reference:
      - api/index.md
      - World and scenarios: api/world.md
      - Belief and camera: api/belief.md
      - Symbolic controller: api/symbolic.md
      - Informative planner: api/informative.md
      - Reactive controller: api/reactive.md
      - The agent: api/agent.md
      - Worlds and missions: api/sim.md
      - Parameters: api/params.md
      - Viewers and plots: api/viz.md
      - Errors: api/errors.md
