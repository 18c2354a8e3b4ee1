# The documentation site: `make docs` builds it into site/ (strict), `make docs-serve` serves it.
site_name: dsh
site_description: Dynamic Schema Hierarchies for robots (Cañas & Matellán 2002) on a Rust core
repo_name: dsh
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _hooks/
hooks:
  - docs/_hooks/cli.py
  - docs/_hooks/parameters.py
  - docs/_hooks/figures.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: teal

markdown_extensions:
  - admonition
  - pymdownx.details
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_if_no_docstring: true
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial:
      - tutorial/index.md
      - 1. A first perceptual and motor schema: tutorial/first-schemas.md
      - 2. Levels, regions and arbitration: tutorial/levels.md
      - 3. The viewer and the trace: tutorial/viewer-and-trace.md
      - 4. gotopoint, navigate and your own schema: tutorial/navigate.md
      - 5. Sweeps and parameter studies: tutorial/sweeps.md
      - 6. The socket servers and legacy clients: tutorial/servers.md
      - 7. Recording and replay: tutorial/recording.md
      - 8. ROS 2: tutorial/ros2.md
  - Concepts:
      - concepts.md
      - The Python API at a glance: python-api.md
  - How-to:
      - Robots and robot schemas: robots.md
      - The simulator and its Pioneer port: simulator.md
      - The viewer: viewer.md
      - Localization: localization.md
      - Recording and replay: recording.md
      - Sweeps and studies: sweeps.md
      - The socket servers: servers.md
      - ROS 2: ros2.md
      - Benchmarks: benchmarks.md
  - Reference:
      - API:
          - dsh: reference/dsh.md
          - dsh.robot: reference/robot.md
          - dsh.behaviors: reference/behaviors.md
          - dsh.sim: reference/sim.md
          - dsh.record: reference/record.md
          - dsh.viewer: reference/viewer.md
          - dsh.servers: reference/servers.md
          - dsh._core: reference/core.md
      - Command line: reference/cli.md
      - Errors: reference/errors.md
