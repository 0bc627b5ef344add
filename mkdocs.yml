site_name: mdep-env
site_description: Gymnasium environment for laser-propelled relativistic lightsails with photon recycling
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
exclude_docs: |
  regenerate.py
  __pycache__/
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
validation:
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Environments:
      - envs/index.md
      - envs/MDEP-v0.md
      - envs/MDEP-Delayed-v0.md
      - envs/MDEP-Identify-v0.md
      - envs/MDEP-Randomized-v0.md
      - envs/MDEP-Payload-v0.md
      - envs/MDEP-Seed-v0.md
      - How the env works: env.md
  - Physics:
      - physics.md
      - model.md
      - solver.md
      - thermal.md
      - optics.md
      - reproduction.md
      - verification.md
  - Control:
      - benchmark.md
      - benchmark_figures.md
      - agents.md
      - main_job.md
      - training.md
      - learning.md
      - sweeps.md
  - inputs.md
  - architecture.md
  - speed.md
  - changelog.md
  - api.md
