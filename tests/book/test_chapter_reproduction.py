"""The chapter "Reproduction report", as the book executes it;
its glued numbers are checked against the library and the paper's table."""

from __future__ import annotations

import math
import tempfile

import numpy as np
import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal import models
from squeal.analysis import site
from squeal.paper import PAPER_PARAMETERS
from squeal.physics import simple_complex
from squeal.stats import fitting, jackknife, significance
from squeal.studies import campaign_files, synthetic

BOOK = chapter_parameters("reproduction")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("reproduction")


@pytest.mark.chapter
def test_paper_numbers_are_the_published_table(glued):
    for name, published in PAPER_PARAMETERS.items():
        if f"paper_{name}" in glued:
            assert glued[f"paper_{name}"] == published.value
    assert round(glued["kappa"], 2) == glued["paper_kappa"] == 1.84
    assert math.isclose(glued["kappa"], 37.2 / (14.3 * math.sqrt(2)))
    assert math.isclose(glued["passes_3y_millions"], 2100 * 365.25 * 3 / 1e6)
    assert 2.0 < glued["passes_3y_millions"]  # "over 2 million wheel passes"
    rh = np.linspace(0, 100, 101)
    margin = simple_complex.fit_simple_model(rh, models.squeal_probability_vs_humidity(rh),
                                             kappa_x=None).margin
    assert math.isclose(glued["margin_published"], margin) and margin > 0


@pytest.mark.chapter
def test_standin_numbers_are_the_library_fit(glued):
    campaign = synthetic.simulate_campaign(seed=BOOK["standin_seed"], years=BOOK["standin_years"],
                                           progress=False)
    with tempfile.TemporaryDirectory() as folder:
        files = campaign_files.write_campaign(campaign, folder, progress=False)
        analysis = site.analyse_site(files["passes"], files["weather"], tz=campaign.design.tz)
        for m in fitting.METHODS:
            fit = analysis.fits[m]
            assert math.isclose(glued[f"alpha_{m}"], fit.alpha, rel_tol=1e-9)
            assert math.isclose(glued[f"beta_{m}_hi"], fit.beta_ci[1], rel_tol=1e-9)
            assert math.isclose(glued[f"r2_{m}"], fit.r2_pearson, rel_tol=1e-9)
    assert math.isclose(glued["standin_passes_millions"], len(campaign.passes) / 1e6)
    speed = campaign.passes["speed_kmh"]
    assert math.isclose(glued["standin_mean_speed"], speed.mean(), rel_tol=1e-9)
    assert glued["standin_threshold_db"] == 90.0
    assert glued["standin_s_crit"] == 0.0 and glued["book_bin_width"] == 10.0
    assert glued["r2_relation"] == ("a higher" if glued["r2_bins"] > 0.87 else "a lower")


@pytest.mark.chapter
def test_the_95_percent_conclusion_is_assessed(glued):
    # R^2 = 0.87 is significant at 5 % from five bins on (t test of a Pearson correlation)
    assert glued["min_bins_r2_paper"] == significance.min_bins_for_significant_r2(0.87) == 5
    assert glued["corr_n_bins"] >= 5
    assert glued["corr_p"] < 0.05 and glued["slope_p_bins"] < 0.05 and glued["slope_p_mle"] < 0.05
    assert glued["slope_stat_bins"] < 0 and glued["slope_stat_mle"] < 0
    # the default block jackknife: at least MIN_BLOCKS blocks, t on blocks - 1 df
    assert glued["slope_df"] >= jackknife.MIN_BLOCKS - 1
    # the correlation test cannot tell the model from a straight line in humidity
    assert glued["corr_rh_r2"] > 0.9 and glued["corr_rh_p"] < 0.05
    assert math.isclose(glued["corr_r2"], glued["r2_bins"], rel_tol=1e-9)


@pytest.mark.chapter
def test_the_significance_figure_and_its_numbers(glued):
    assert "Figure" in glued["fig_significance"]
    # the paper's R^2 is significant from min_bins on: the critical R^2 crosses it there
    n = glued["min_bins_r2_paper"]
    assert significance.critical_r2(n) < glued["paper_r_squared"] < significance.critical_r2(n - 1)
    for name in ("corr_p_text", "corr_rh_p_text", "slope_p_text_bins", "slope_p_text_mle"):
        assert glued[name].startswith("below 10") and "e-" not in glued[name], name


def test_limitations_and_the_three_items_of_future_work_are_mapped():
    from chapter_runner import chapter_path

    text = chapter_path("reproduction").read_text()
    section = text[text.index("## The paper's limitations and future work"):]
    rows = [line for line in section.splitlines() if line.startswith("| ")][2:]
    future = [row for row in rows if row.startswith("| Future work")]
    assert [row.split(":")[0] for row in future] == [
        "| Future work 1", "| Future work 2", "| Future work 3"]
    assert all(row.count("|") == 4 for row in rows)  # each says what was done and what not
    # S_crit ~ 0 is not marked reproduced: it is the paper's assumption
    s_crit = next(line for line in text.splitlines() if line.startswith("| Critical damping"))
    assert "reproduced" not in s_crit and "not identified" in s_crit
