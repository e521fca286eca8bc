# The documentation site: `mkdocs build --strict` (output in site/), arranged for learning: a
# tutorial, how-to guides, reference and explanation (nav, below). The pages of docs/ as they
# are; the README (home page), the changelog, the validation READMEs, the spec reference, the
# registry and the API reference are added at build time by docs/gen_reference.py.
site_name: taichi_dem
site_description: Discrete Element Method on Taichi for vibration-induced granular capillarity
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false
exclude_docs: |
  *.py
  __pycache__/

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

hooks:
  - docs/gen_reference.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - How-to guides:
      - Write a run spec: howto/write-a-spec.md
      - Run on a GPU: howto/gpu.md
      - Sweep on a Dask cluster: howto/dask-cluster.md
      - View runs in ParaView and OVITO: howto/viewers.md
      - Cross-check against LAMMPS: howto/crosscheck-lammps.md
      - Add a contact sub-model (extending): EXTENDING.md
  - Reference:
      - Command lines: reference/commands.md
      - Spec reference: reference/spec.md
      - "Runs: the bed, the drive, the checks": reference/runs.md
      - Registry: reference/registry.md
      - Output files and variables: reference/outputs.md
      - Reliability and reproducibility: reference/reliability.md
      - "Python API: an overview": reference/python.md
      - "API: taichi_dem": api/taichi_dem.md
      - "API: analysis": api/analysis.md
      - Code layout: reference/layout.md
      - Tests, CI and the site: reference/testing.md
      - Changelog: changelog.md
  - Explanation:
      - The model: MODEL.md
      - Results: RESULTS.md
      - Cross-check: CROSSCHECK.md
      - Performance: explanation/performance.md
      - Validation:
          - The frictionless control: validation/damping/README.md
          - LAMMPS cross-check: validation/lammps/README.md
          - LIGGGHTS controls: validation/liggghts/README.md
          - Control laws table: figures/control_laws.md
          - The controls in the paper's silo: figures/wide_silo_controls.md
          - The ladder in grain size: figures/ladder.md
          - "The paper-size run: its first periods": figures/paper_size.md
          - The runs' digests: results/README.md
