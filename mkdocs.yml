site_name: execplain
site_description: Explainable robot action execution models — relational preconditions checked by clingo, Gaussian-process success models
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    - scheme: default
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - How it works: how-it-works.md
  - Using it:
      - The command line: cli.md
      - The Python API: python.md
      - The REST service: rest.md
      - Python client and ROS 2: client.md
      - Using execplain from ROS 2: ros2.md
      - The dashboard: dashboard.md
      - Security and limits: security.md
  - Actions:
      - Actions are data: actions.md
      - Spec reference: spec.md
      - "Example: a user action": examples/place_object/README.md
      - "Example: a mixed feature": examples/slide_puck/README.md
      - The ASP side (clingo): asp.md
      - Samplers: samplers.md
  - Experiments and results:
      - The paper's experiments: experiments.md
      - Measured figures: results.md
      - Lifelong learning at scale: scale.md
      - Transfer to objects never seen: transfer.md
      - Active acquisition: active.md
      - "The panda world: an arm and a camera": panda_world.md
  - Design choices: design.md
  - Contributing: contributing.md
