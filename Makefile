# Two commands matter: `make book` (the HTML book) and `make test` (every check).
# Each target bootstraps what it needs, so both work on a fresh clone.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

# The Python that .venv is built with: PYTHON if given (make setup PYTHON=python3.13), else the
# first of python3.11, python3.12, python3.13 on PATH that runs (.ci/find-python).
PYTHON ?=
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-setup
# Deterministic runs.
export PYTHONHASHSEED := 0
export PIP_DISABLE_PIP_VERSION_CHECK := 1

.PHONY: help setup system book test lint pytest check-html pdf check-pdf clean

help:
	@echo "make book   execute every chapter and write the HTML book to _build/html"
	@echo "make test   lint, the book, every test (reading the chapters the book executed), the book in Chromium"
	@echo "make setup  create .venv with the pinned environment (done by book/test as needed)"
	@echo "make lint   ruff over src, tests, benchmarks and chapters"
	@echo "make check-html  build the book and check every page in headless Chromium (offline)"
	@echo "make pdf    the whole book as one PDF, _build/pdf/book.pdf (printed by Chromium)"
	@echo "make clean  remove build output and caches (keeps .venv)"

# The stamp is newer than the lock file and pyproject.toml once the environment matches them.
# Every pin installs from a wheel (--only-binary): nothing is compiled, on 3.11, 3.12 or 3.13.
$(STAMP): requirements.lock pyproject.toml
	py=$$(PYTHON='$(PYTHON)' bash .ci/find-python $(VENV)); \
	  test -x $(BIN)/python || $$py -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade "pip==$$(sed -n 's/^pip==//p' requirements.lock)"
	$(BIN)/python -m pip install --quiet --only-binary :all: -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	@echo "make setup: $(VENV) has $$($(BIN)/python -V)"
	touch $@

# Also when the stamp is fresh: a PYTHON= of another version than .venv's is one line, not ignored.
setup: $(STAMP)
	@PYTHON='$(PYTHON)' bash .ci/find-python $(VENV) >/dev/null

# System needs besides Python (Debian's Chromium): installed with apt-get when run as root,
# else one line naming the command to run, before anything else starts.
system:
	@bash .ci/system-needs

# --all: every chapter is re-executed on every build, so a change in src/squeal can never leave
# stale numbers or figures in the book (Sphinx alone re-reads only changed chapters).
# SQUEAL_MEMO=on: the chapters' slow deterministic studies keep their results under
# data/generated/memo/, keyed by every argument, the squeal source and the library versions
# (squeal.memo), so a second build recomputes only what changed.
book: setup
	SQUEAL_MEMO=on $(BIN)/jupyter-book build . --all -W --keep-going

# Chapters (and the report notebook of `squeal report`) are linted as the notebooks they become
# (ruff reads .ipynb cell by cell).
lint: setup
	$(BIN)/ruff check src tests _ext $(wildcard benchmarks)
	rm -rf _build/lint && mkdir -p _build/lint
	for f in chapters/*.md src/squeal/report/template.md; do \
	  grep -q '{code-cell}' $$f || continue; \
	  $(BIN)/jupytext --quiet --to ipynb --output _build/lint/$$(basename $$f .md).ipynb $$f; \
	done
	$(BIN)/ruff check _build/lint/*.ipynb

# On every CPU (pytest-xdist): tests are handed out one at a time, except that the tests of a
# module sharing a module-scoped fixture go to one worker (tests/conftest.py).
PYTEST_WORKERS := -n auto --dist loadgroup

pytest: system setup
	$(BIN)/python -m pytest $(PYTEST_WORKERS) src/squeal tests

# Every page of the built book in headless Chromium (/usr/bin/chromium), served on 127.0.0.1 and
# opened from disk, with all other hosts blocked; screenshots go to _build/screenshots/.
check-html: system book
	rm -rf _build/screenshots
	$(BIN)/python tests/html_check.py _build/html --screenshots _build/screenshots

# The whole book as one PDF, printed by Chromium from the chapters `make book` executed
# (_ext/book_pdf.py; nothing is executed again), then checked (tests/pdf_check.py).
pdf: system book
	$(BIN)/python _ext/book_pdf.py

check-pdf: pdf
	$(BIN)/python tests/pdf_check.py _build/pdf/book.pdf

# The book is built first, and the chapter tests read the chapters it executed
# (tests/chapter_runner.py) instead of executing them again: each chapter runs once.
test: export SQUEAL_EXECUTED_CHAPTERS = $(CURDIR)/_build/jupyter_execute/chapters
test: system lint book pytest check-html check-pdf

clean:
	rm -rf _build .pytest_cache .ruff_cache .hypothesis data/generated/memo
	find . -name __pycache__ -not -path './.venv/*' -prune -exec rm -rf {} +
