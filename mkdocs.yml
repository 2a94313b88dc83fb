site_name: synth
site_description: Optimisation-driven synthesis of low-stiffness mechanisms for active constant-force systems
docs_dir: docs
strict: true
theme:
  name: mkdocs

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Model and derivations: model.md
  - Python API: api.md

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_root_heading: true
            show_source: false
            members_order: source
            heading_level: 3

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true

# arithmatex (generic) writes the TeX as \( ... \) and \[ ... \]; MathJax typesets it in the browser.
# Without it (offline) the TeX source stays readable as it is.
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js
