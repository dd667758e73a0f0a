site_name: sb3-trust
site_description: TRPO, PPO, A2C and A3C for Stable-Baselines3, built for robotics
docs_dir: docs
site_dir: site
# pages as page.html, so the built site also reads from file:// and links are plain files
use_directory_urls: false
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

extra_css:
  - stylesheets/extra.css

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Algorithms:
      - Overview: algorithms/index.md
      - TRPO: algorithms/trpo.md
      - PPO: algorithms/ppo.md
      - A2C: algorithms/a2c.md
      - A3C: algorithms/a3c.md
      - Policies and normalization: policies.md
  - Using it:
      - Command line: cli.md
      - Configs, presets and RL Zoo: configs.md
      - Tuning: tuning.md
      - Checkpoints and resuming: checkpoints.md
      - Loading models safely: safe-loading.md
  - Results:
      - Performance: performance.md
      - Learning results: results.md
      - 1M-step benchmark: benchmark.md
      - Reliability: reliability.md
  - API reference:
      - Algorithms: api/algorithms.md
      - Policies: api/policies.md
      - Presets: api/presets.md
      - Checkpoints: api/checkpoints.md
      - Loading: api/loading.md
      - Tuning: api/tuning.md
      - Errors and environments: api/errors.md
  - Changelog: changelog.md

# tables made by the benchmark scripts beside their CSVs; the pages include or link them
# the griffe extension the API reference uses and the hook below; not pages
exclude_docs: |
  /_ext/

not_in_nav: |
  /tuner/tuner_search.md
  /tuner/ablation/tuner_ablation.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.magiclink

hooks:
  - docs/_ext/wide_pages.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles
            docstring_section_style: list
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_"]
            heading_level: 2

watch:
  - sb3_trust
