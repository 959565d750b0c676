# The documentation site: `mkdocs serve` (or `mkdocs build --strict -d site`) from the checkout.
# Needs the toolkit installed (`pip install .`) plus mkdocs-material and mkdocstrings-python;
# tests/test_docs.py builds it with --strict.
site_name: youBot adaptive torque control
site_description: KUKA youBot model in Pinocchio, Jacobian guidance and adaptive torque control
docs_dir: docs
exclude_docs: |    # generated Markdown that pages include (pymdownx.snippets), not pages of their own
  results/faults_summary.md
strict: true
validation:          # with --strict, each of these fails the build
  omitted_files: warn
  absolute_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              # the docstrings list several parameters on one line ("q, dq: ...") and use
              # free-form sections; griffe's style warnings would fail the strict build
              warnings: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.snippets:  # docs/results/*.md written by `youbot docs`, included where they belong
      base_path: ["."]
      check_paths: true
  - toc:
      permalink: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

nav:
  - Overview: index.md
  - The model: model.md
  - The thesis' math: math.md
  - Guidance: guidance.md
  - Adaptive control: adaptive.md
  - Simulation: simulation.md
  - Identification: identification.md
  - Gain maps: sweep.md
  - Faults and safety: safety.md
  - Feel a push, teach, yield: teach-yield.md
  - Speed: speed.md
  - Commands: commands.md
  - Testing: testing.md
  - Results:
      - Fault matrices: results/faults.md
      - Reproducing the thesis: reproduction.md
  - API reference:
      - youbot_model: api/youbot_model.md
      - control: api/control.md
      - control.core: api/control-core.md
      - control.sim: api/control-sim.md
      - control.experiments: api/control-experiments.md
      - control.viz: api/control-viz.md
      - control.apps: api/control-apps.md
