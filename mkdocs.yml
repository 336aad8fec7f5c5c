# The documentation site: `make docs` builds it in strict mode into site/ (offline: no font,
# script or style is fetched from anywhere; tests/test_docs_site.py checks the built HTML).
site_name: ebcage
site_description: Synthesis and certification of energy-bounded caging grasps for planar grippers (EBCS-2D)
docs_dir: docs
site_dir: site
use_directory_urls: false      # the built site opens from disk (file://) without a server
strict: true
exclude_docs: |
  /README.md

theme:
  name: material
  custom_dir: scripts/docs_theme   # search hidden when the site is opened from disk (see main.html)
  font: false                  # no Google Fonts: the system's fonts
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    scheme: default
    primary: indigo

plugins:
  - search
  - mkdocstrings:               # no `inventories:` (they would be downloaded)
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - scripts/griffe_sphinx_roles.py:SphinxRoles   # :func:`x` in docstrings -> links
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 2
            merge_init_into_class: true

extra:
  generator: false             # no "Made with" link out of the site

hooks:
  - scripts/docs_hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.inlinehilite

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Your first cage: tutorials/first-cage.md
      - Your own part and gripper: tutorials/own-part-and-gripper.md
      - Push grasps: tutorials/push-grasps.md
      - A batch on a cluster: tutorials/batch-on-a-cluster.md
      - Designing a gripper: tutorials/designing-a-gripper.md
      - Reading a report: tutorials/reading-a-report.md
  - How-to:
      - Choose synth's options: how-to/synth-options.md
      - Refine to a target gap: how-to/anytime.md
      - Bound one pose: how-to/bounds-of-one-pose.md
      - Validate in physics: how-to/physics.md
      - Use the built-in grippers and parts: how-to/library.md
      - Errors and limits: how-to/errors-and-limits.md
  - Guides: []                 # every docs/guide/*.md, added by scripts/docs_hooks.py
  - The method:
      - What the numbers mean: method.md
  - Reference:
      - Command line: reference/cli.md
      - Python API: []         # one page per room of the package, written by scripts/docs_hooks.py
      - File formats: reference/file-formats.md
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
  - Changelog: changelog.md
