# The clce-fem documentation: `make docs` (= .venv/bin/mkdocs build --strict -d site), or
# `.venv/bin/mkdocs serve` while writing. Needs the [docs] extra of pyproject.toml.
# tools/docs_hooks.py renders demos/*.py as pages and brings the files outside docs/ that the
# pages link to (validation/REPORT.md, benchmarks/RESULTS.md, their figures) into the site.
site_name: clce-fem
site_description: >-
  Finite-element and reduced models of the pneumatic inflation of programmed cholesteric
  liquid-crystal-elastomer hollow fibres
docs_dir: docs
site_dir: site

theme:
  name: readthedocs
  highlightjs: false        # code is highlighted at build time (pymdownx.highlight, Pygments)
  navigation_depth: 3
  collapse_navigation: false

extra_css:
  - css/pygments.css
  - css/extra.css

hooks:
  - tools/docs_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: false
            docstring_options:
              warn_unknown_params: false

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.superfences

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

# Every link, anchor and page checked: `--strict` turns each of these into an error.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - The model: model.md
  - Command line: commands.md
  - Outputs of a run: outputs.md
  - Fields and file formats: fields.md
  - Parallel runs and sweeps: parallel.md
  - Install: install.md
  - Validation: validation.md
  - Performance: performance.md
  - Demos:
      - Inflation (3D and axisymmetric): demos/inflate.md
      - Reduced models: demos/membrane.md
      - Through a snap by volume: demos/volume.md
      - Programming: demos/program.md
      - Pictures: demos/render.md
  - API reference:
      - clce_fem: api/index.md
      - clce_fem.run: api/run.md
      - clce_fem.model.params: api/params.md
      - clce_fem.model.presets: api/presets.md
  - History: history.md
