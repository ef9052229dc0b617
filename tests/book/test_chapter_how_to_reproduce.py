"""The chapter "How to reproduce this book", as the book executes it; its glued numbers checked."""

from __future__ import annotations

import csv

import pytest
from chapter_runner import run_chapter

from squeal.paths import ROOT


def pinned_lines() -> list[str]:
    lines = (ROOT / "requirements.lock").read_text().splitlines()
    return [line for line in lines if line and not line.startswith("#")]


@pytest.mark.chapter
def test_how_to_reproduce_counts_the_lock_file():
    glued = run_chapter("how-to-reproduce")
    assert glued["n_pinned_packages"] == len(pinned_lines())
    assert all("==" in line for line in pinned_lines())
    assert glued["n_key_packages"] == 12


@pytest.mark.chapter
def test_how_to_reproduce_table_follows_its_parameter():
    glued = run_chapter("how-to-reproduce", {"key_packages": ["numpy", "Sphinx"]})
    assert glued["n_key_packages"] == 2


@pytest.mark.chapter
def test_how_to_reproduce_quotes_the_latest_ci_measurement():
    with open(ROOT / "benchmarks" / "results" / "ci.csv", newline="") as f:
        last = list(csv.DictReader(f))[-1]
    glued = run_chapter("how-to-reproduce")
    # the run is dated; its commit is data of benchmarks/results/ci.csv, not prose
    assert "ci_commit" not in glued and glued["ci_started_utc"] == last["started_utc"]
    assert glued["ci_tests_passed"] == int(last["tests_passed"])
    assert "Figure" in glued["fig_ci_phases"]
    for key in ("total", "setup", "lint", "pytest", "book", "browser_check", "pdf"):
        minutes, seconds = divmod(round(float(last[f"{key}_s"])), 60)
        shown = glued[f"ci_{key}"]
        assert shown == (f"{minutes} min {seconds:02d} s" if minutes else f"{seconds} s"), key
    # the phases add up to the whole run (each is the time up to the next one's first line)
    phases = sum(float(last[f"{k}_s"]) for k in
                 ("setup", "lint", "pytest", "book", "browser_check", "pdf"))
    assert abs(phases - float(last["total_s"])) < 1.0
    assert int(last["tests_passed"]) > 0
