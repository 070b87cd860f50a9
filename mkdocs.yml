# The documentation site: `mkdocs build --strict` (mkdocs-material) writes it into site/.
# Its tables of observation, actions, reward, cost, variants and output columns are written from the code by
# docs/gen_tables.py (tests/test_docs_site.py fails when they differ).
site_name: deepsea-gym
site_description: A deep-ocean nodule-mining system (ship, lift pipe, buffer, hose, tracked miner) as a Gymnasium environment
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  gen_tables.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - toc.follow
    - content.code.copy

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started:
      - Set up and first runs: getting-started.md
      - Scenarios: scenarios.md
  - Environment:
      - Overview: environment.md
      - DeepSeaPathFollowingYawRate-v0 (default): env/DeepSeaPathFollowingYawRate-v0.md
      - DeepSeaPathFollowing-v0: env/DeepSeaPathFollowing-v0.md
      - DeepSeaPathFollowingSteer-v0: env/DeepSeaPathFollowingSteer-v0.md
      - DeepSeaPathFollowingHeading-v0: env/DeepSeaPathFollowingHeading-v0.md
      - DeepSeaMining-v0: env/DeepSeaMining-v0.md
      - DeepSeaMining-v1: env/DeepSeaMining-v1.md
      - DeepSeaMining-v2: env/DeepSeaMining-v2.md
      - DeepSeaMiningResidual-v1: env/DeepSeaMiningResidual-v1.md
      - DeepSeaMiningRandomized-v1: env/DeepSeaMiningRandomized-v1.md
  - Outputs: outputs.md
  - Model:
      - Equations, frames and parameters: model.md
      - Miner: miner.md
      - Pipeline: pipeline.md
      - Coupled system: coupled-system.md
  - Validation: validation.md
  - Training and the benchmark:
      - Training and comparing controllers: training.md
      - Benchmark: benchmark.md
  - Operation-mode sweeps: sweeps.md
  - Performance: performance.md
  - Security: security.md
  - Architecture: architecture.md
  - Changelog: changelog.md
