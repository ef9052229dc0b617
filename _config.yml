# Jupyter Book 1.x configuration (Sphinx based). See README.md for how the book is built.
title: "Probabilistic prediction of wheel squeal under field humidity variation — an executable reproduction"
author: "The squeal reproduction team"
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [_build, .venv, .pytest_cache, .ruff_cache, .hypothesis, _ext, "**.ipynb_checkpoints", README.md, data/README.md]

execute:
  # Every chapter is executed on every build; a cell error fails the build.
  execute_notebooks: force
  timeout: 600
  allow_errors: false
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

html:
  # Download menu: the chapter's MyST source (.md) and, for executed chapters, the executed
  # notebook (.ipynb; provided by _ext/offline_assets.py).
  use_download_button: true
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true
  # Nothing that talks to another host: no comments, no analytics.
  comments:
    hypothesis: false
    utterances: false

# No Binder / Colab / Thebe: the book is read offline, and run with `make book`.
launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  thebe: false

latex:
  latex_documents:
    targetname: book.tex

bibtex_bibfiles:
  - references.bib

sphinx:
  # Book plumbing in _ext/: the paper's equation numbers, offline MathJax + notebook downloads,
  # chapters executed in parallel, kernels forked from a process with the libraries imported,
  # {numref} targets unpickled once per page,
  # author-year labels in the bibliography, break opportunities in long names and code lines.
  local_extensions:
    paper_equations: _ext/
    offline_assets: _ext/
    author_year_labels: _ext/
    parallel_read: _ext/
    fork_kernels: _ext/
    numref_targets: _ext/
    line_breaks: _ext/
  config:
    # Chapters are executed in parallel processes, longest first (_ext/parallel_read.py);
    # 0 = one process per CPU. Every chapter is still executed on every build.
    book_read_jobs: 0
    # Each chapter's kernel is a fresh process forked from one that has already imported
    # ipykernel, numpy, pandas, scipy and matplotlib (_ext/fork_kernels.py); false: started as
    # `python -m ipykernel_launcher`, each importing them again.
    book_fork_kernels: true
    # MathJax 3 from the pinned django-static-mathjax package, copied to _build/html/mathjax/ by
    # _ext/offline_assets.py. The path is relative to _static/; SVG output needs no web fonts.
    mathjax_path: ../mathjax/tex-svg.js
    # Author-year citations in round brackets, "Rudd (1976)" (_ext/author_year_labels.py).
    bibtex_reference_style: author_year_round
    # The bibliography list labelled "Rudd, 1976" like the citations (_ext/author_year_labels.py).
    bibtex_default_style: authoryear
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    numfig: true
    numfig_format:
      figure: "Figure %s"
      table: "Table %s"
      code-block: "Listing %s"
    # Off so that _ext/paper_equations.py can give equations the paper's numbers (14), not 1, 2.
    math_numfig: false
    math_eqref_format: "({number})"
    html_show_sourcelink: true
    # Search results without text snippets: fetching them is blocked for a book opened from disk
    # (file://), where it would log a console error for every hit.
    html_show_search_summary: false
    suppress_warnings: []
