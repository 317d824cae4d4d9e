site_name: lfjax
site_description: >-
  Leader–follower navigation through a wall gap and a narrow door in pure JAX: a reproduction of a hybrid
  Dueling DDQN + PER + frame-stacking + curriculum paper, and a faster learner (PQN) for the same task.
docs_dir: docs
repo_url: https://github.com/lfjax/lfjax
repo_name: lfjax/lfjax
strict: true

theme:
  name: material
  features:
    - navigation.tabs
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - navigation.footer
    - toc.follow
    - search.highlight
    - search.suggest
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

extra_css:
  - stylesheets/extra.css

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_if_no_docstring: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - tables
  - admonition
  - attr_list
  - md_in_html
  - def_list
  - footnotes
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.tabbed:
      alternate_style: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Using lfjax:
      - The environment: environment.md
      - Training: training.md
      - Scaling out: scaling.md
      - Evaluation: evaluation.md
      - Deploying a policy: deploying.md
  - Results:
      - Findings: findings.md
      - The paper vs ours: paper_vs_ours.md
      - "PQN, the default learner": pqn.md
      - Platoons: platoons.md
  - Reference:
      - The world (specification): world.md
      - API: api.md
      - Performance: performance.md
      - Project log: log.md
