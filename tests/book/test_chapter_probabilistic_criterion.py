"""The chapter "The probabilistic criterion", as the book executes it; its glued numbers checked
against the library."""

from __future__ import annotations

import math

import numpy as np
import pytest
from chapter_runner import chapter_parameters, run_chapter
from scipy import stats

from squeal import models
from squeal.physics import contact, probability
from squeal.studies import synthetic

BOOK = chapter_parameters("probabilistic-criterion")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("probabilistic-criterion")


@pytest.mark.chapter
def test_counts_per_day(glued):
    p_dry, p_humid = models.squeal_probability_vs_humidity([0.0, 100.0])
    assert glued["passes_per_day"] == 2100
    low, high = probability.squeal_count_interval(2100, p_dry, glued["count_level_percent"] / 100)
    assert (glued["count_dry_low"], glued["count_dry_high"]) == (low, high)
    assert math.isclose(glued["count_dry_mean"], 2100 * p_dry, rel_tol=1e-12)
    assert math.isclose(glued["count_humid_sd"], math.sqrt(2100 * p_humid * (1 - p_humid)),
                        rel_tol=1e-12)
    assert glued["count_dry_high"] < glued["count_humid_low"]
    assert glued["ends_separate"] == "do not overlap"  # as the prose, glued, says
    # ... but the stand-in's days span less: ranges at its driest/wettest and 5/95 % days
    rh = synthetic.simulate_days(seed=BOOK["standin_seed"])["rh_percent"]
    assert (glued["rh_days_min"], glued["rh_days_max"]) == (rh.min(), rh.max())
    assert glued["rh_days_min"] > 30
    p = models.squeal_probability_vs_humidity([glued["rh_days_p05"], glued["rh_days_p95"]])
    low, high = probability.squeal_count_interval(2100, p, 0.95)
    assert (glued["count_p05_high"], glued["count_p95_low"]) == (high[0], low[1])
    assert glued["extremes_separate"] == ("do not overlap" if glued["count_min_high"]
                                          < glued["count_max_low"] else "overlap")
    # the prose says single days separate only at the extremes
    assert glued["extremes_separate"] == "do not overlap"
    assert glued["percentiles_separate"] == "overlap"


@pytest.mark.chapter
def test_figure_4_areas_are_the_published_curve(glued):
    p_dry, p_humid = models.squeal_probability_vs_humidity([0.0, 100.0])
    assert math.isclose(glued["p_fig4_dry"], p_dry, rel_tol=1e-12)
    assert math.isclose(glued["p_fig4_humid"], p_humid, rel_tol=1e-12)
    assert glued["p_fig4_humid"] > glued["p_fig4_dry"]
    v_star = models.threshold_speed_kmh(np.array([0.6, 0.38]))
    assert math.isclose(glued["v_star_dry"], v_star[0]) and math.isclose(glued["v_star_humid"],
                                                                         v_star[1])
    assert math.isclose(glued["sd_s_dry"], 0.6 * 14.3)
    assert "Figure" in glued["fig_damping_distributions"]


@pytest.mark.chapter
def test_monte_carlo_within_three_standard_errors(glued):
    assert glued["n_rh_levels"] == BOOK["n_rh_levels"] >= 5
    assert glued["n_passes_mc"] == BOOK["n_passes_mc"]
    assert glued["mc_all_within_3se"] == "True"
    assert glued["mc_n_within_3se"] == BOOK["n_rh_levels"]
    assert 0 <= glued["mc_max_abs_z"] < 3
    assert glued["mc_max_published_diff"] < 1e-12
    table = probability.monte_carlo_check_complex(np.linspace(0, 100, BOOK["n_rh_levels"]),
                                                  BOOK["n_passes_mc"], seed=BOOK["seed"])
    assert math.isclose(glued["mc_max_abs_z"], table["z"].abs().max(), rel_tol=1e-12)


@pytest.mark.chapter
def test_negative_speeds_and_speed_laws(glued):
    assert math.isclose(glued["p_negative_percent"],
                        100 * probability.negative_speed_fraction(37.2, 14.3), rel_tol=1e-12)
    assert 15 < glued["negative_share_dry_percent"] < 20
    mu = np.array([0.6, 0.38])
    for law in ("normal", "truncated_normal", "gamma", "lognormal"):
        expected = probability.squeal_probability_speed_law(mu, law=law)
        assert math.isclose(glued[f"p_{law}_dry"], expected[0], rel_tol=1e-12)
        assert math.isclose(glued[f"p_{law}_humid"], expected[1], rel_tol=1e-12)
    # the normal cut at zero is not moment-matched: its mean and sd move
    cut = probability.speed_distribution(37.2, 14.3, "truncated_normal")
    assert (glued["cut_mean_kmh"], glued["cut_sd_kmh"]) == (cut.mean(), cut.std())
    assert glued["cut_mean_kmh"] > 37.2 and glued["cut_sd_kmh"] < 14.3
    assert glued["p_lognormal_dry"] < glued["p_gamma_dry"] < glued["p_truncated_normal_dry"] \
        < glued["p_normal_dry"]


@pytest.mark.chapter
def test_normality_of_x(glued):
    assert math.isclose(glued["xi_sat_dry_mrad"], 1e3 * contact.saturation_creepage(0.6, 100e3))
    # speed only: X bounded, nearly normal, its spread far smaller than speed's
    assert abs(glued["x_speed_skewness"]) < 0.3 and glued["x_speed_qq_r"] > 0.99
    assert glued["x_speed_cv_percent"] < glued["speed_cv_percent"] / 4
    assert glued["x_speed_kappa"] < 0  # X < 0 on the falling branch, unlike eq (15)'s 1.84
    # speed, load and creepage: passes in partial slip have X ~ 1/V, and the cut normal law of
    # speed has density at V = 0, so E|X| diverges: no moments. The sample's standard deviation
    # wanders from draw to draw far more than its median does.
    assert glued["share_partial_slip_percent"] > 0
    assert glued["n_redraws"] == 4 and glued["n_x_samples"] == BOOK["n_x_samples"]
    assert glued["x_all_sd_min"] <= glued["x_all_sd_max"]
    assert glued["x_all_sd_ratio"] - 1 > 10 * glued["x_all_median_spread_percent"] / 100
    assert not any(name.startswith(("x_all_skewness", "x_all_mean", "normal_ratio_all"))
                   for name in glued)  # the moments of the full sample are not quoted
    assert 0.8 < glued["normal_ratio_speed_dry"] < 1.0
    assert math.isclose(glued["normal_underestimate_speed_dry_percent"],
                        100 * (1 - glued["normal_ratio_speed_dry"]), rel_tol=1e-12)
    assert glued["robust_error_all_max_percent"] == pytest.approx(100 * max(
        abs(glued["robust_ratio_all_dry"] - 1), abs(glued["robust_ratio_all_humid"] - 1)))
    assert 0.8 < glued["robust_ratio_all_dry"] < 1.2
    assert "Figure" in glued["fig_x_distribution"]


@pytest.mark.chapter
def test_why_the_normal_law_misses_the_lower_tail(glued):
    # the direction the prose states: a longer lower tail at 2 sigma, a shorter upper one
    assert glued["x_speed_skewness"] < 0
    assert glued["x_speed_share_below_percent"] > glued["normal_share_2sd_percent"] \
        > glued["x_speed_share_above_percent"]
    assert math.isclose(glued["normal_share_2sd_percent"], 100 * stats.norm.cdf(-2.0))
    # the sample's thresholds lie further out than the normal law's quantiles ...
    assert glued["z_threshold_speed_dry"] < glued["z_normal_dry"] < -1.9
    assert glued["z_threshold_speed_humid"] < glued["z_normal_humid"]
    # ... and the bound -N(1-A)B lies beyond both, near z = -2.8, below every sampled pass
    bound = -100e3 * (1 - contact.POLACH_A) * contact.POLACH_B_S_PER_M
    assert math.isclose(glued["x_bound"], bound, rel_tol=1e-6)
    assert glued["x_bound_z"] < glued["x_speed_z_min"] < glued["z_threshold_speed_dry"]
    assert -3.0 < glued["x_bound_z"] < -2.6
    assert math.isclose(glued["normal_share_bound_percent"],
                        100 * stats.norm.cdf(glued["x_bound_z"]))
