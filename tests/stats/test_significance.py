"""Tests of squeal.stats.significance: the tests behind "correlated ... with 95 % confidence"."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from squeal.stats import fitting, significance
from squeal.studies import synthetic


def test_correlation_test_matches_the_t_formula_and_scipy():
    rng = np.random.default_rng(3)
    model = np.linspace(0.02, 0.06, 8)
    observed = model + rng.normal(0, 0.004, size=8)
    t = significance.bin_correlation_test(observed, model)
    r = np.corrcoef(observed, model)[0, 1]
    assert t["r"] == pytest.approx(r) and t["n_bins"] == 8
    assert t["t"] == pytest.approx(r * math.sqrt(6) / math.sqrt(1 - r**2))
    assert t["p_value"] == pytest.approx(2 * stats.t.sf(abs(t["t"]), 6))


def test_correlation_test_of_unrelated_bins_is_not_significant_most_of_the_time():
    rng = np.random.default_rng(4)
    p_values = [significance.bin_correlation_test(rng.normal(size=7), np.arange(7.0))["p_value"]
                for _ in range(400)]
    # under H0 the p-value is uniform: about 5 % below 0.05
    assert 0.02 < np.mean(np.array(p_values) < 0.05) < 0.09


def test_min_bins_for_significance_is_the_first_n_that_rejects():
    n = significance.min_bins_for_significant_r2(0.87)
    r = math.sqrt(0.87)
    def p(k):
        return 2 * stats.t.sf(r * math.sqrt(k - 2) / math.sqrt(0.13), k - 2)
    assert p(n) < 0.05 <= p(n - 1)
    assert significance.min_bins_for_significant_r2(0.5) > n  # weaker correlation needs more
    with pytest.raises(ValueError):
        significance.bin_correlation_test([0.1, 0.2], [0.1, 0.2])


def test_slope_test_agrees_with_the_fit_interval():
    days = synthetic.simulate_days(seed=5, n_days=400)
    fit = fitting.fit_squeal_model(days, kappa=37.2 / (14.3 * math.sqrt(2)), method="mle")
    test = significance.slope_test(fit)
    assert test["beta"] == fit.beta
    # the interval excludes zero exactly when the two-sided p-value is below 1 - confidence
    excludes_zero = not (fit.beta_ci[0] < 0 < fit.beta_ci[1])
    assert excludes_zero == (test["p_value"] < 1 - fit.confidence)
    # and its half-width is the quantile times the same standard error
    quantile = (stats.t.ppf(0.975, test["df"]) if fit.n_months else stats.norm.ppf(0.975))
    assert (fit.beta_ci[1] - fit.beta_ci[0]) / 2 == pytest.approx(quantile * test["se"])


def test_a_stand_in_without_humidity_effect_fails_the_slope_test_at_the_nominal_rate():
    # beta = 0 in the generator: the test should not call beta significant
    design = synthetic.CampaignDesign(beta=0.0)
    days = synthetic.simulate_days(seed=6, n_days=730, design=design)
    fit = fitting.fit_squeal_model(days, kappa=37.2 / (14.3 * math.sqrt(2)), method="mle")
    assert significance.slope_test(fit)["p_value"] > 0.01
