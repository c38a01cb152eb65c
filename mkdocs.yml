# The documentation site: `mkdocs serve` to read it locally, `mkdocs build --strict`
# (what .ci/run runs) to check it: every warning (a broken link, a nav entry with no
# file, a docstring griffe cannot parse) fails the build.
site_name: gaitsynth
site_description: >-
  Learning gait control of multi-legged robots: the GARIC gait synthesizer of
  Karalarli (2003), its kinematic hexapod, terrain and fixed gaits.
site_dir: site
docs_dir: docs
strict: true
validation:  # a link to a missing heading fails the build too
  anchors: warn
exclude_docs: |  # the build's own scripts, not pages
  hooks/
  *.py
  *.sh

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes  # reference/index.md is the Reference section's own page
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: teal

hooks:
  - docs/hooks/cli.py  # renders reference/cli.md from every command's --help

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/hooks/griffe_rst.py  # the docstrings' reST tables and roles as Markdown
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_object_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 2

markdown_extensions:
  - admonition
  - tables
  - attr_list
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - The gait synthesizer: concepts/synthesizer.md
      - GARIC, the learners: garic.md
      - Physics: physics.md
      - Learners compared: compare.md
  - How-to:
      - A new reward: how-to/new-reward.md
      - A new rule base: how-to/new-rule-base.md
      - A new terrain: how-to/new-terrain.md
      - A new robot: how-to/new-robot.md
  - Reference:
      - reference/index.md
      - Architecture: architecture.md
      - Top level: reference/gaitsynth.md
      - Robot: reference/robot.md
      - Gaits: reference/gaits.md
      - Task: reference/task.md
      - Synthesizer: reference/synth.md
      - GARIC: reference/garic.md
      - Learners: reference/learners.md
      - Environments: reference/envs.md
      - Physics: reference/physics.md
      - Runs, traces, analysis, plots: reference/trace.md
      - Command line: reference/cli.md
  - Decisions: decisions/index.md
  - Results: results/index.md
  - Changelog: changelog.md
