"""The chapter "Likelihood, holdout and rival models", as the book executes it;
its glued numbers are checked against the library run independently on the same synthetic
campaigns."""

from __future__ import annotations

import math

import numpy as np
import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal.stats import diagnostics, fitting, humiditybins, jackknife, overdispersion, rivals
from squeal.studies import synthetic

BOOK = chapter_parameters("likelihood")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("likelihood")


@pytest.fixture(scope="module")
def standin():
    days = synthetic.simulate_days(seed=0, n_days=BOOK["standin_days"])
    kappa = synthetic.truth_parameters()["kappa"]
    return days, kappa


@pytest.mark.chapter
def test_likelihood_numbers_are_the_librarys(glued, standin):
    days, kappa = standin
    assert glued["n_days"] == len(days)
    for method in fitting.METHODS:
        fit = fitting.fit_squeal_model(days, kappa, method=method)
        d = diagnostics.fit_diagnostics(fit, days)
        assert math.isclose(glued[f"ll_{method}"], d.log_likelihood, rel_tol=1e-9)
        assert math.isclose(glued[f"aic_{method}"], d.aic, rel_tol=1e-9)
        assert math.isclose(glued[f"dispersion_{method}"], d.dispersion, rel_tol=1e-9)
    # the stand-in is overdispersed, its scatter-free twin is not
    assert glued["dispersion_mle"] > 1.5 and abs(glued["dispersion_calm"] - 1.0) < 0.25


@pytest.mark.chapter
def test_holdout_and_comparison_are_the_librarys(glued, standin):
    days, kappa = standin
    cut = rivals.default_holdout_from(days)
    assert glued["holdout_from"] == f"{cut:%Y-%m-%d}"
    _, score, train, _ = fitting.fit_with_holdout(days, kappa, cut, method="mle")
    assert glued["holdout_days"] == score.n_days and glued["train_days"] == len(train)
    assert math.isclose(glued["holdout_gain"], score.gain, rel_tol=1e-9)
    c = rivals.compare_rivals(days, kappa, holdout_from=cut)
    t = c.table
    assert math.isclose(glued["daic_bb"], t.loc["complex", "aic"] - t.loc["beta_binomial", "aic"],
                        rel_tol=1e-6)
    assert glued["ll_diff_probit"] < 1e-6  # the complex model is a probit in H
    assert glued["ll_diff_probit_text"].startswith(("below 10⁻", "exactly 0"))
    assert math.isclose(glued["gamma_hat"], c.fits["curvature"].params["gamma"], rel_tol=1e-6)
    assert glued["r2_min"] <= glued["r2_max"] <= 1.0
    for name in ("fig_calibration", "fig_rivals"):
        assert "Figure" in glued[name]
    assert glued["verdict_bb"] == "resolved" and glued["verdict_constant"] == "resolved"
    expected = ("resolved" if abs(t.loc["logistic", "qaic"] - t.loc["complex", "qaic"]) > 2
                else "not resolved")
    assert glued["verdict_logistic"] == expected
    # the bin count the prose quotes is the stand-in's, not a number typed from the paper
    bins = humiditybins.humidity_bins(days)
    assert glued["n_bins_used"] == int((bins["n_days"] >= 2).sum())
    assert "e" not in glued["rho_bb_text"] and "× 10" in glued["rho_bb_text"]


@pytest.mark.chapter
def test_study_shares_add_up(glued):
    assert glued["study_campaigns"] == BOOK["study_campaigns"]
    for key in ("standin", "calm"):
        total = sum(glued[f"win_{key}_aic_{m}"] for m in
                    ("complex", "constant", "logistic", "curvature", "beta_binomial"))
        assert math.isclose(total, 100.0)
        assert glued[f"win_{key}_aic_constant"] == 0.0
        assert 0.0 <= glued[f"complex_within2_{key}"] <= 100.0


@pytest.mark.chapter
def test_intervals_use_the_fits_block_jackknife(glued, standin):
    """The interval the chapter recommends is the one squeal fit reports: the delete-one-block
    jackknife with blocks chosen from the data, not calendar months."""
    days, kappa = standin
    table = overdispersion.interval_table(days, kappa)
    fit = fitting.fit_squeal_model(days, kappa, method="mle")
    assert fit.interval == "block"
    assert table.loc["jackknife", ["beta_lo", "beta_hi"]].tolist() == pytest.approx(fit.beta_ci)
    assert math.isclose(glued["se_beta_jackknife"], table.loc["jackknife", "se_beta"],
                        rel_tol=1e-9)
    assert np.isfinite(glued["se_over_sd_standin_jackknife"])


@pytest.mark.chapter
def test_friction_slope(glued):
    # beta scales as 1/mu1: a slope 20 % steeper gives beta/1.2
    assert math.isclose(glued["beta_slope_up"], -1.20 / 1.2, rel_tol=1e-12)
    assert glued["v_star_spread"] < 1e-9


@pytest.mark.chapter
def test_level_is_the_fits_constant(glued):
    assert glued["ci_level"] == 100 * jackknife.CONFIDENCE
