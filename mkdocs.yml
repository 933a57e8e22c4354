site_name: walker
site_description: A fast, tested redirected-walking (RDW) simulator in Python
docs_dir: docs
strict: true

nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Tutorials:
      - Your own room: tutorials/own-room.md
      - Your own controller: tutorials/own-controller.md
      - Analysing trials.csv: tutorials/analysing-trials.md
      - Collision tests: tutorials/collision-tests.md
  - World format: world-format.md
  - Studies: studies.md
  - Model: model.md
  - Drivers: drivers.md
  - Live sessions: live.md
  - Visibility index: visindex.md
  - Controllers: controllers.md
  - Resets: resets.md
  - Metrics: metrics.md
  - Statistics: statistics.md
  - CLI: cli.md
  - Python API: api.md
  - Plugins: plugins.md
  - Paper reproduction: paper.md
  - Differences: differences.md

# docs/hooks/ holds the site's hooks, docs/examples/ the tutorials' plugin package: not pages
exclude_docs: |
  hooks/
  examples/

hooks:
  - docs/hooks/walker_docs.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

extra_css:
  - stylesheets/extra.css

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            extensions:
              - docs/hooks/griffe_rst.py:RstHabits
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            show_symbol_type_heading: true
