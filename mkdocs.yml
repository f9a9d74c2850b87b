site_name: tcl — transferable constraint learning
site_description: Recover the constraints hidden in demonstrations and reuse them to solve new tasks safely.
repo_name: tcl-rl
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Install: install.md
  - Environments:
      - Overview: environments/index.md
      - TrayCarry: environments/tray_carry.md
      - WallFollow: environments/wall_follow.md
      - Wipe: environments/wipe.md
      - PandaTrayCarry: environments/panda_tray_carry.md
      - PandaWallFollow: environments/panda_wall_follow.md
      - Your own scenarios: environments/custom_scenarios.md
      - Scripted experts: environments/experts.md
      - Throughput: environments/throughput.md
  - Algorithms:
      - SACLag: algorithms/sac_lag.md
      - TCL: algorithms/tcl.md
      - Baselines: algorithms/baselines.md
  - Benchmark: benchmark.md
  - Results: results.md
  - Reliability: reliability.md
  - API:
      - Demonstrations: api/demonstrations.md
      - Evaluation: api/evaluation.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            heading_level: 2
markdown_extensions:
  - admonition
  - tables
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
