"""benchmarks/bench_ci.py splits a CI run into the phases the how-to-reproduce page quotes."""

from __future__ import annotations

import csv
import importlib.util

import pytest

from squeal.paths import ROOT

spec = importlib.util.spec_from_file_location("bench_ci", ROOT / "benchmarks" / "bench_ci.py")
bench_ci = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench_ci)

# The recipe lines make echoes for `make test`, as in the Makefile, with output between them.
ECHOED = [(0.0, "== environment: Python 3.11.7, 2 cores\n"),
          (1.0, ".venv/bin/python -m pip install --quiet -r requirements.lock\n"),
          (61.0, ".venv/bin/ruff check src tests _ext benchmarks\n"),
          (62.0, "All checks passed!\n"),
          (70.0, ".venv/bin/jupyter-book build . --all -W --keep-going\n"),
          (179.0, ".venv/bin/python -m pytest -n auto --dist loadgroup src/squeal tests\n"),
          (439.0, "==== 802 passed in 259.00s ====\n"),
          (440.0, ".venv/bin/python tests/html_check.py _build/html --screenshots x\n"),
          (500.0, ".venv/bin/python _ext/book_pdf.py\n"),
          (520.0, ".venv/bin/python tests/pdf_check.py _build/pdf/book.pdf\n")]


def test_phases_run_from_one_echoed_command_to_the_next():
    seconds = bench_ci.phase_seconds(ECHOED, end=531.0)
    assert seconds == {"setup": 61.0, "lint": 9.0, "book": 109.0, "pytest": 261.0,
                       "browser_check": 60.0, "pdf": 31.0}
    assert sum(seconds.values()) == 531.0


def test_the_phases_match_the_makefile_recipes():
    makefile = (ROOT / "Makefile").read_text().replace("$(BIN)", ".venv/bin")
    for name, pattern in bench_ci.PHASES[1:]:
        assert pattern.search(makefile), name


def test_rows_keep_the_columns_of_the_results_file():
    with open(bench_ci.RESULTS, newline="") as f:
        header = next(csv.reader(f))
    assert tuple(header) == bench_ci.COLUMNS
    assert {f"{name}_s" for name, _ in bench_ci.PHASES} <= set(header)


def test_a_missing_or_misordered_phase_is_refused():
    without_book = [line for line in ECHOED if "jupyter-book" not in line[1]]
    with pytest.raises(ValueError, match="'book' not found"):
        bench_ci.phase_seconds(without_book, end=531.0)
    # the PDF printed before the browser check ran: not the Makefile's order
    swapped = [(430.0, line) if "book_pdf" in line else (t, line) for t, line in ECHOED]
    with pytest.raises(ValueError, match="out of order"):
        bench_ci.phase_seconds(swapped, end=531.0)


def test_pytest_summary_gives_the_tests_passed():
    counts = [int(m[1]) for _, line in ECHOED for m in [bench_ci.PASSED.search(line)] if m]
    assert counts == [802]
