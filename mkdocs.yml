# The API reference and the docs pages: `pip install -e ".[docs]"`, then `mkdocs serve` (or
# `mkdocs build --strict`, as CI does). The reference is generated from the docstrings.
site_name: subgoal_rl
site_description: Reference implementation, specification and proofs of Murata's controlled use of subgoals in RL
docs_dir: docs
site_dir: build/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

# The pages link to files of the checkout outside docs/ (../spec/..., ../ports/js/README.md):
# the hooks put those files in the site under repository/ and point the links at them, so a
# link to a missing page is an error; `python -m tools.site_check build/site` checks every
# link and anchor of the built HTML, and that no raw Sphinx role is shown.
hooks:
  - tools/site_hooks.py

validation:
  links:
    not_found: warn
    absolute_links: info
    unrecognized_links: info

nav:
  - Home: index.md
  - The equations (math): method.md
  - Equations to code and tests: equations.md
  - Reproduction of the paper: reproduction.md
  - Subgoal audit:
      - audit.md
      - "Benchmark: test-6 split (unseen)": audit/bench-test-6.md
      - "Benchmark: test-5 split": audit/bench-test-5.md
      - "Benchmark: test-5 before the avoid vote": audit/bench-test-5-before-avoid.md
      - "Benchmark: test-5 with the Gymnasium problems": audit/bench-test-5-gym.md
      - "Benchmark: test-4 split": audit/bench-test-4.md
      - "Benchmark: test-4 with the Gymnasium problems": audit/bench-test-4-gym.md
      - "Benchmark: test-3 split": audit/bench-test-3.md
      - "Benchmark: test-2 split": audit/bench-test-2.md
      - "Benchmark: test split": audit/bench-test.md
      - "Benchmark: test-1 split": audit/bench-test-1.md
      - "Benchmark: test-1, the rule's first version": audit/bench-test-1-first-rule.md
      - "Benchmark: calibration split": audit/bench-calibration.md
  - Errors: errors.md
  - Proofs: proofs.md
  - Mutation testing: mutation.md
  - Performance: performance.md
  - Porting: porting.md
  - Gymnasium and beyond: ecosystem.md
  - Beyond the paper (extensions): extensions.md
  - API reference:
      - api/index.md
      - Top level (learn, audit): api/top-level.md
      - Equations and control: api/equations.md
      - Graph, config, worlds: api/model.md
      - Engines and the loop: api/engines.md
      - Experiments: api/experiments.md
      - Audit: api/audit.md
      - Gymnasium: api/gym.md
      - Conformance: api/conformance.md
      - Benchmark: api/benchmark.md
      - Command line: api/commands.md

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            # The docstrings' Sphinx roles (:func:`learn` ...) become links (tools/griffe_roles.py).
            extensions:
              - tools/griffe_roles.py:SphinxRoles
            docstring_options:
              # "engine, workers, cache, progress: ..." documents several parameters at once
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js
