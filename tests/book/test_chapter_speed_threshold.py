"""The chapter "The speed threshold, pass by pass", as the book executes it; the threshold holds
by construction, and the numbers are the library's."""

from __future__ import annotations

import math

import pytest
from chapter_runner import chapter_parameters, glued_figure_records, run_chapter

from squeal.stats import fitting, speedthreshold
from squeal.studies import synthetic

BOOK = chapter_parameters("speed-threshold")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("speed-threshold")


@pytest.mark.chapter
def test_speed_threshold_holds_by_construction(glued):
    assert glued["share_hidden_both"] == 0.0
    assert 0.0 <= glued["share_above"] < 20.0
    assert glued["v_star_min"] < glued["v_star_max"]
    assert math.isclose(glued["v_star_paper_dry"], 9.505, abs_tol=1e-3)
    assert glued["v_star_paper_dry"] < glued["v_star_paper_wet"]


@pytest.mark.chapter
def test_numbers_are_the_librarys(glued):
    days = synthetic.simulate_days(seed=0, n_days=BOOK["standin_days"])
    fit = fitting.fit_squeal_model(days, synthetic.truth_parameters()["kappa"], method="mle")
    campaign = synthetic.simulate_campaign(seed=0, years=BOOK["speed_years"], progress=False)
    check, _, _ = speedthreshold.check_synthetic_campaign(campaign, fit.alpha, fit.beta)
    assert glued["speed_passes"] == check.n_passes
    assert math.isclose(glued["threshold_slope"], check.threshold_slope_kmh_per_rh, rel_tol=1e-9)
    assert math.isclose(glued["transition_width"], check.transition_width_kmh, rel_tol=1e-9)


@pytest.mark.chapter
def test_the_figure_is_marked_synthetic(glued):
    assert "Figure" in glued["fig_speed_threshold"]
    assert glued_figure_records("speed-threshold")["fig_speed_threshold"]["synthetic"] is True
