"""The chapter "Simple versus complex model", as the book executes it; its glued numbers checked
against the library and against the at-a-glance chapter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal import models
from squeal.physics import simple_complex
from squeal.stats import humiditybins, jackknife
from squeal.studies import synthetic

BOOK = chapter_parameters("simple-vs-complex")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("simple-vs-complex")


@pytest.mark.chapter
def test_complex_model_gives_the_at_a_glance_curve(glued):
    at_a_glance = run_chapter("at-a-glance")
    assert math.isclose(glued["p_complex_dry"], at_a_glance["p_dry"], rel_tol=1e-12)
    assert math.isclose(glued["p_complex_humid"], at_a_glance["p_humid"], rel_tol=1e-12)
    assert glued["complex_vs_published_max_diff"] < 1e-12
    assert math.isclose(glued["kappa"], at_a_glance["kappa"], rel_tol=1e-12)
    assert round(glued["kappa"], 2) == 1.84


@pytest.mark.chapter
def test_simplified_model_needs_s_crit_above_c(glued):
    # no cap argument borrowing kappa_X = 1.84 any more: the trend-sign argument stands alone
    assert "p_cap" not in glued and "simple_margin" not in glued
    # fitted to the published curve, the margin (S_crit - c)/(p^2 sigma_X) is positive, with
    # kappa_X fitted too (it is not eq (15)'s speed ratio)
    rh = np.linspace(0, 100, BOOK["n_rh_points"])
    fit = simple_complex.fit_simple_model(rh, models.squeal_probability_vs_humidity(rh),
                                       kappa_x=None)
    assert math.isclose(glued["simple_margin_free"], fit.margin, rel_tol=1e-9)
    assert math.isclose(glued["simple_kappa_free"], fit.kappa_x, rel_tol=1e-9)
    assert glued["simple_margin_free"] > 0
    assert glued["simple_r2"] > 0.9
    # with m < 0 (S_crit = 0 < c) squeal falls with humidity, at the fitted kappa_X ...
    assert glued["p_example_humid"] < glued["p_example_dry"]
    assert glued["example_change_percent"] < 0
    assert glued["example_damping_over_p2_sigma_x"] == -glued["example_margin"] > 0
    assert glued["trend_at_zero"] == 0.0
    # ... and at any kappa_X: the sign of the trend is the sign of m alone
    mu_ends = models.friction_from_humidity(np.array([100.0, 0.0]))
    for kappa_x in (-1.0, 0.0, 1.84, 3.0):
        for margin, sign in ((-0.2, -1), (0.2, 1)):
            humid, dry = simple_complex.squeal_probability_simple_margin(mu_ends, margin, kappa_x)
            assert np.sign(humid - dry) == sign


@pytest.mark.chapter
def test_what_eq16_absorbs(glued):
    line = simple_complex.inverse_friction_line(0.38, 0.6)
    assert math.isclose(glued["line_slope"], line.slope, rel_tol=1e-12)
    assert math.isclose(glued["line_residual"], line.max_abs_error, rel_tol=1e-12)
    # the family differs from the published curve by more for more structural damping
    assert 0 < glued["family_diff_25"] < glued["family_diff_50"] < glued["family_diff_100"]
    assert glued["p_wet_100"] < glued["p_wet_50"] < glued["p_wet_25"] < glued["p_wet_0"]
    # the prose says the most damped member peaks inside the humidity range and turns down
    assert 0 < glued["rh_peak_last_percent"] < 100
    assert glued["gamma_0"] == 0 < glued["gamma_1"] < glued["gamma_2"] < glued["gamma_3"]
    # the differences are resolvable by the stand-in's own bin intervals ("not small")
    days = synthetic.simulate_days(seed=BOOK["standin_seed"])
    bins = humiditybins.humidity_bins(days)
    bins = bins[bins["n_days"] >= 2]
    half = (bins["ci_hi"] - bins["ci_lo"]) / 2
    assert math.isclose(glued["half_width_median"], half.median(), rel_tol=1e-12)
    assert glued["half_width_min"] <= glued["half_width_median"] <= glued["half_width_max"]
    assert (glued["standin_rh_lo"], glued["standin_rh_hi"]) == (days["rh_percent"].min(),
                                                                days["rh_percent"].max())
    # unrefitted, the members lie several median half-widths from the published curve ...
    assert glued["family_diff_standin_50"] > 2 * glued["half_width_median"]
    assert glued["family_diff_standin_100"] <= glued["family_diff_100"]
    # ... but a campaign refits alpha and beta at its bins, and what is left is the curvature
    # the prose compares with each bin's own half-width
    assert glued["n_standin_bins"] == len(bins)
    for g in (0.25, 0.5, 1.0):
        key = int(100 * g)
        left = simple_complex.curvature_after_refit(g, bins["rh_mean"].to_numpy())
        assert math.isclose(glued[f"refit_left_{key}"], float(np.max(np.abs(left))),
                            rel_tol=1e-9)
        assert glued[f"refit_left_{key}"] < glued[f"family_diff_standin_{key}"]
        assert math.isclose(glued[f"refit_over_half_{key}"],
                            float(np.max(np.abs(left) / half.to_numpy())), rel_tol=1e-9)
    assert glued["refit_over_half_25"] < 1 < glued["refit_over_half_100"]  # "only a strongly
    # damped wheel would leave a trace of a few half-widths in one bin"
    assert glued["refit_over_half_100"] < 5
    assert math.isclose(glued["family_diff_over_half_100"],
                        glued["family_diff_standin_100"] / glued["half_width_median"])
    assert 0.1 < glued["family_rel_diff_100"] < 0.5


@pytest.mark.chapter
def test_monte_carlo_of_the_physical_model(glued):
    assert glued["n_rh_levels"] == BOOK["n_rh_levels"] >= 5
    assert glued["mc_all_within_3se"] == "True"
    assert glued["mc_n_within_3se"] == BOOK["n_rh_levels"]
    assert glued["mc_max_abs_z"] < 3
    table = simple_complex.monte_carlo_check_sensitivities(
        np.linspace(0, 100, BOOK["n_rh_levels"]), BOOK["n_passes_mc"], seed=BOOK["seed"],
        **simple_complex.complex_model_from_eq16(glued["gamma_mc"]))
    assert math.isclose(glued["mc_max_abs_z"], table["z"].abs().max(), rel_tol=1e-12)
    assert glued["mc_max_diff_published"] > 0.001  # the c/(mu p^2) curvature shows


@pytest.mark.chapter
def test_sensitivity_and_identifiability(glued):
    assert glued["jacobian_rank"] == 2
    assert glued["singular_ratio_3"] < 1e-10
    assert glued["singular_ratio_3_text"].startswith("below 10⁻")
    assert glued["compensation_max_diff"] < 1e-12
    p_fast = models.squeal_probability_vs_humidity(
        [0.0, 100.0], models.PAPER_MODEL.replace(mean_speed_kmh=glued["fast_kmh"]))
    assert glued["fast_kmh"] > 37.2
    assert math.isclose(glued["p_fast_dry"], p_fast[0]) and glued["p_fast_dry"] < 0.0264
    for name in ("fig_simple_model", "fig_eq16_family", "fig_sensitivity"):
        assert "Figure" in glued[name]


@pytest.mark.chapter
def test_level_is_the_fits_constant(glued):
    assert glued["ci_level"] == 100 * jackknife.CONFIDENCE
