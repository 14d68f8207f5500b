# The docs site: `make docs` regenerates the generated pages (scripts/make_docs.py) and builds it
# with `mkdocs build --strict` into site/ (CI runs the same).
site_name: SkyGrip
site_description: Aerial manipulation near flowers, in MuJoCo - Gymnasium envs, a classical expert, learned baselines
repo_url: https://github.com/skygrip/skygrip
edit_uri: ""
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
not_in_nav: |
  /curves/data/**
nav:
  - Home: index.md
  - Usage: usage.md
  - Environments:
      - Overview and spaces: envs/index.md
      - SkyGrip-Hover-v0: envs/hover.md
      - SkyGrip-Approach-v0: envs/approach.md
      - SkyGrip-Align-v0: envs/align.md
      - SkyGrip-Pollinate-v0: envs/pollinate.md
  - The 5 cm metric: metric.md
  - Results: results.md
  - The expert: expert.md
  - Faults: faults.md
  - RL baselines: rl.md
  - Imitation (BC, DAgger): imitation.md
  - Camera-only student: student.md
  - The whole mission: mission.md
  - Side by side: comparison.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Design: design.md
  - Development: development.md
  - Changelog: changelog.md
