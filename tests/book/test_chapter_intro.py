"""The introduction, as the book executes it: the paper's numbers it quotes are the table's, and
its three findings are computed on the page (the probit in humidity, the eq (16) family, the
sign of dX/dV), not typed."""

from __future__ import annotations

import math
import re

import pytest
from chapter_runner import chapter_parameters, chapter_path, run_chapter

from squeal import __version__, models
from squeal.book.buildinfo import git_commit
from squeal.paper import PAPER_PARAMETERS, paper_value
from squeal.physics import contact, dynamics
from squeal.stats import rivals
from squeal.studies import synthetic

BOOK = chapter_parameters("intro")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("intro")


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
    assert (glued["alpha_paper"], glued["beta_paper"]) == (1.19, -1.20)


@pytest.mark.chapter
def test_the_three_findings_are_computed(glued):
    # (1) the complex model and a probit in H have the same likelihood on the same counts
    days = synthetic.simulate_days(seed=0, n_days=BOOK["standin_days"])
    kappa = synthetic.truth_parameters()["kappa"]
    difference = abs(rivals.fit_complex(days, kappa).log_likelihood(days)
                     - rivals.fit_trend_in_h(days, "probit").log_likelihood(days))
    assert math.isclose(glued["ll_difference"], difference, abs_tol=1e-9) and difference < 1e-6
    assert glued["ll_difference_text"].startswith(("below 10⁻", "exactly 0"))
    # (2) structurally damped members of the family fit the published line
    assert glued["family_damping_max"] > 0 and glued["gamma_max"] > 0
    assert glued["family_line_error_text"].startswith(("below 10⁻", "exactly 0"))
    # (3) dX/dV negative near saturation, positive in full sliding
    mu = float(models.friction_from_humidity(50.0))
    assert glued["xv_min"] < 0 < glued["xv_max"]
    saturation = 1e3 * float(contact.saturation_creepage(mu, 100e3))
    assert math.isclose(glued["saturation_mrad"], saturation)
    assert abs(glued["xv_sign_change_mrad"] - saturation) < 0.3 * saturation  # "near saturation"
    slope = dynamics.system_parameter_x_speed_slope(100e3, 0.004, 37.2 / 3.6, mu) / 3.6
    assert glued["xv_min"] <= slope
    assert "Figure" in glued["fig_intro"]


def test_the_findings_box_has_three_findings_and_no_standin_r2():
    text = chapter_path("intro").read_text()
    box = text[text.index("```{admonition} The book's three findings"):]
    box = box[:box.index("\n```\n")]
    assert len(re.findall(r"^\d\. ", box, re.M)) == 3
    assert "r_squared" not in box and "r2" not in box  # no R^2 of the stand-in beside 0.87


def test_intro_says_what_is_not_computed():
    """'Every number is computed' admits its exceptions: the published values and the
    committed benchmark results."""
    text = " ".join(chapter_path("intro").read_text().split())
    assert "benchmarks/results/" in text and "squeal.paper" in text


@pytest.mark.chapter
def test_intro_carries_the_build_stamp(glued):
    stamp = glued["build_stamp"]
    commit = git_commit()
    assert re.fullmatch(r"commit \S+, built \d{4}-\d\d-\d\d \d\d:\d\d UTC, squeal \S+", stamp)
    assert f"commit {commit}," in stamp and stamp.endswith(f"squeal {__version__}")
