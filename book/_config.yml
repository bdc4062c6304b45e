# Jupyter Book 1.x configuration. Build from the repository root:
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml -W   (or: make book)
title: "visgrasp-lite: Deep Vision for Prosthetic Grasp, executed"
author: visgrasp-lite contributors
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [".venv/*", "_build/*", "results/*", "tests/*", "benchmarks/*", "README.md", "**/.ipynb_checkpoints", ".pytest_cache/*", "**/.pytest_cache", ".hypothesis/*", ".cache/*", "chapters/results/*", "book/drafts/*"]

execute:
  # cache: `make book` first executes every chapter into an emptied cache (book/execute.py)
  execute_notebooks: cache
  cache: _build/.jupyter_cache
  timeout: 1800
  allow_errors: false

parse:
  myst_enable_extensions: [dollarmath, amsmath, colon_fence, deflist]

bibtex_bibfiles:
  - book/references.bib

sphinx:
  config:
    bibtex_reference_style: author_year
    suppress_warnings: ["mystnb.unknown_mime_type"]
    html_show_copyright: false
