"""The introduction, executed with papermill: the paper's numbers it quotes are the table's, and
the key-results box's SYNTHETIC numbers are the stand-in's, as the field-fit chapter computes
them."""

from __future__ import annotations

import ast
import math
import re

import jupytext
import pytest
from chapter_runner import chapter_path, run_chapter

from squeal import __version__
from squeal.analysis import site
from squeal.book import standin
from squeal.book.buildinfo import git_commit
from squeal.paper import PAPER_PARAMETERS, paper_value
from squeal.studies import synthetic

SMALL = {"standin_years": 1}  # the 1-year stand-in the field-fit chapter's test also uses


@pytest.fixture(scope="module")
def glued():
    return run_chapter("intro", SMALL)


def parameters(name: str) -> dict:
    """The assignments of a chapter's ``parameters`` cell."""
    cell = next(c for c in jupytext.read(chapter_path(name)).cells
                if "parameters" in c.metadata.get("tags", []))
    return {t.id: ast.literal_eval(node.value) for node in ast.parse(cell.source).body
            if isinstance(node, ast.Assign) for t in node.targets}


@pytest.mark.chapter
def test_intro_quotes_the_published_table(glued):
    quoted = {name.removeprefix("paper_") for name in glued} & set(PAPER_PARAMETERS)
    assert quoted == {"curve_radius_m", "axle_passes_per_day", "mean_speed_kmh", "sd_speed_kmh",
                      "r_squared", "monitoring_years", "analysis_years"}
    for name in quoted:
        assert glued[f"paper_{name}"] == paper_value(name), name
    assert (glued["paper_tone_min_khz"], glued["paper_tone_max_khz"]) == (0.6, 10.0)
    assert glued["paper_r_squared"] == 0.87 and glued["paper_axle_passes_per_day"] == 2100
    assert (glued["paper_mean_speed_kmh"], glued["paper_sd_speed_kmh"]) == (37.2, 14.3)


@pytest.mark.chapter
def test_key_results_are_the_standin_analysis(glued):
    files = standin.standin_files(seed=0, years=1)
    analysis = site.analyse_site(files["passes"], files["weather"],
                                 tz=synthetic.CampaignDesign().tz, methods=("bins",))
    days = analysis.table.days
    assert glued["standin_passes_per_day"] == float(days["n_passes"].mean())
    assert glued["standin_mean_speed_kmh"] == analysis.table.mean_speed_kmh
    assert glued["standin_sd_speed_kmh"] == analysis.table.sd_speed_kmh
    assert glued["standin_r2_bins"] == analysis.fits["bins"].r2_pearson
    # a synthetic number is not a copy of the paper's
    assert not math.isclose(glued["standin_r2_bins"], glued["paper_r_squared"], abs_tol=0.01)


def test_key_results_box_uses_the_field_fit_chapters_campaign():
    intro, field_fit = parameters("intro"), parameters("field-fit")
    assert intro["standin_seed"] == field_fit["standin_seed"]
    assert intro["standin_years"] == field_fit["standin_years"]
    assert intro["bin_width_percent"] == field_fit["bin_width_percent"]


def test_key_results_box_says_synthetic_and_links_each_number():
    text = chapter_path("intro").read_text()
    box = text[text.index("```{admonition} Key results"):]
    box = box[:box.index("\n```\n")]
    assert "SYNTHETIC" in box.splitlines()[0] and "**SYNTHETIC** stand-in" in box
    rows = [line for line in box.splitlines() if line.startswith("| ") and "standin_" in line]
    assert len(rows) == 3
    for row in rows:
        book_cell = row.split("|")[3]
        assert "{ref}" in book_cell or "{numref}" in book_cell, row


@pytest.mark.chapter
def test_intro_carries_the_build_stamp(glued):
    stamp = glued["build_stamp"]
    commit = git_commit()
    assert re.fullmatch(r"commit \S+, built \d{4}-\d\d-\d\d \d\d:\d\d UTC, squeal \S+", stamp)
    assert f"commit {commit}," in stamp and stamp.endswith(f"squeal {__version__}")
