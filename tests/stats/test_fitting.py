"""squeal.stats.fitting: binning, the two fits of alpha and beta, R^2, and unfittable data."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from squeal import models
from squeal.errors import SquealError
from squeal.stats import fitting, humiditybins, jackknife
from squeal.studies import recovery, synthetic

KAPPA = float(models.speed_ratio_kappa(37.2, 14.3))
ALPHA, BETA = 1.19, -1.20


def simulated_days(seed: int, n_days: int = 400, passes_per_day: int = 2100,
                   sd_mu: float = 0.0, alpha: float = ALPHA, beta: float = BETA) -> pd.DataFrame:
    """Per-day counts drawn straight from the model (optionally with day-to-day friction
    scatter of sd ``sd_mu``), RH spread over 5-100 %."""
    rng = np.random.default_rng(seed)
    rh = np.clip(rng.normal(60.0, 20.0, n_days), 5.0, 100.0)
    mu = models.friction_from_humidity(rh) + rng.normal(0.0, sd_mu, n_days)
    p = models.squeal_probability_complex(mu, alpha, beta, KAPPA)
    n = rng.poisson(passes_per_day, n_days)
    return pd.DataFrame({"n_passes": n, "n_squeal": rng.binomial(n, p), "rh_percent": rh})


def test_bin_edges_default_and_uneven():
    assert humiditybins.humidity_bin_edges().tolist() == [float(x) for x in range(0, 101, 10)]
    assert humiditybins.humidity_bin_edges(15.0).tolist() == [0, 15, 30, 45, 60, 75, 90, 100]
    assert humiditybins.humidity_bin_edges(100.0).tolist() == [0.0, 100.0]


@pytest.mark.parametrize("width", [0.0, -5.0, 101.0, math.nan, math.inf])
def test_bad_bin_width_is_a_user_error(width):
    with pytest.raises(SquealError, match="bin width"):
        humiditybins.humidity_bin_edges(width)


def test_bin_index_puts_100_in_the_last_bin_and_edges_in_the_upper_bin():
    edges = humiditybins.humidity_bin_edges(10.0)
    idx = humiditybins.humidity_bin_index([0.0, 10.0, 19.999, 20.0, 90.0, 100.0], edges)
    assert idx.tolist() == [0, 1, 1, 2, 9, 9]
    with pytest.raises(SquealError, match="0-100"):
        humiditybins.humidity_bin_index([101.0], edges)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 3000), st.floats(0.0, 1.0),
                          st.floats(0.0, 100.0)), min_size=1, max_size=60),
       st.sampled_from([5.0, 10.0, 12.5, 20.0, 30.0]))
def test_bins_match_a_direct_recomputation(rows, width):
    n = np.array([r[0] for r in rows])
    days = pd.DataFrame({"n_passes": n,
                         "n_squeal": np.floor(n * np.array([r[1] for r in rows])).astype(int),
                         "rh_percent": [r[2] for r in rows]})
    bins = humiditybins.humidity_bins(days, width)
    edges = humiditybins.humidity_bin_edges(width)
    assert len(bins) == len(edges) - 1
    assert bins["n_days"].sum() == len(days)
    for k, row in bins.iterrows():
        last = k == len(bins) - 1
        inside = (days.rh_percent >= edges[k]) & (
            (days.rh_percent <= edges[k + 1]) if last else (days.rh_percent < edges[k + 1]))
        sel = days[inside]
        assert row.n_days == len(sel)
        if len(sel) == 0:
            assert math.isnan(row.p_mean) and math.isnan(row.rh_mean)
            continue
        p = sel.n_squeal / sel.n_passes
        assert math.isclose(row.p_mean, p.mean(), abs_tol=1e-12)
        assert math.isclose(row.rh_mean, sel.rh_percent.mean(), abs_tol=1e-9)
        if len(sel) < 2:
            assert math.isnan(row.ci_lo) and math.isnan(row.ci_hi)
        else:
            half = stats.t.ppf(0.975, len(sel) - 1) * p.std(ddof=1) / math.sqrt(len(sel))
            assert math.isclose(row.ci_hi - row.p_mean, half, abs_tol=1e-12)
            assert math.isclose(row.p_mean - row.ci_lo, half, abs_tol=1e-12)


def test_r_squared_two_ways():
    r2p, r2d = fitting.r_squared([0.1, 0.2, 0.3], [0.2, 0.4, 0.6])
    assert math.isclose(r2p, 1.0)  # perfectly correlated ...
    assert r2d < 0.0  # ... but far off: the coefficient of determination sees it
    r2p, r2d = fitting.r_squared([0.1, 0.2, 0.3], [0.1, 0.2, 0.3])
    assert math.isclose(r2p, 1.0) and math.isclose(r2d, 1.0)
    assert all(math.isnan(r) for r in fitting.r_squared([0.1], [0.1]))


@pytest.mark.parametrize("method", fitting.METHODS)
def test_noise_free_counts_give_back_the_parameters(method):
    # Ten RH values, each bin holding days at one RH, counts rounded from a huge n.
    rh = np.repeat(np.arange(5.0, 100.0, 10.0), 3)
    n = np.full(rh.size, 10**7)
    p = fitting.squeal_probability_fitted(rh, ALPHA, BETA, KAPPA)
    days = pd.DataFrame({"n_passes": n, "n_squeal": np.round(n * p).astype(np.int64),
                         "rh_percent": rh})
    fit = fitting.fit_squeal_model(days, KAPPA, method=method)
    assert fit.alpha == pytest.approx(ALPHA, abs=1e-4)
    assert fit.beta == pytest.approx(BETA, abs=1e-4)
    assert fit.r2_pearson == pytest.approx(1.0, abs=1e-8)
    assert fit.r2_determination == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("method", fitting.METHODS)
def test_intervals_cover_the_generating_parameters(seed, method):
    fit = fitting.fit_squeal_model(simulated_days(seed, sd_mu=0.01), KAPPA, method=method)
    assert fit.alpha_ci[0] < ALPHA < fit.alpha_ci[1]
    assert fit.beta_ci[0] < BETA < fit.beta_ci[1]
    assert fit.alpha_ci[1] - fit.alpha_ci[0] < 0.5


def test_mle_dispersion_sees_day_to_day_scatter():
    plain = fitting.fit_squeal_model(simulated_days(3), KAPPA, method="mle")
    scattered = fitting.fit_squeal_model(simulated_days(3, sd_mu=0.03), KAPPA, method="mle")
    assert 0.8 < plain.dispersion < 1.25  # pure binomial: Pearson chi2/df near 1
    assert scattered.dispersion > 2.0
    width = np.diff(scattered.beta_ci)[0] / np.diff(plain.beta_ci)[0]
    assert width > 1.3  # the quasi-binomial scale widens the interval


def test_mle_is_tighter_than_the_bins_fit_over_many_campaigns():
    fits = {m: [fitting.fit_squeal_model(simulated_days(s, sd_mu=0.01), KAPPA, method=m).beta
                for s in range(12)] for m in fitting.METHODS}
    assert np.std(fits["mle"]) < np.std(fits["bins"])


def test_fitted_curve_does_not_depend_on_how_mu_is_parametrised():
    days = simulated_days(4, sd_mu=0.01)
    a = fitting.fit_squeal_model(days, KAPPA, method="mle")
    b = fitting.fit_squeal_model(days, KAPPA, method="mle", mu_intercept=0.5,
                                 mu_slope_per_rh_percent=-0.004)
    assert b.beta != pytest.approx(a.beta, rel=0.1)
    rh = np.linspace(0, 100, 11)
    np.testing.assert_allclose(a.probability(rh), b.probability(rh), rtol=1e-6)
    np.testing.assert_allclose(a.bins["p_model"], b.bins["p_model"], rtol=1e-6)


def test_p_model_is_the_fitted_probability_at_the_bins_mean_rh():
    fit = fitting.fit_squeal_model(simulated_days(5), KAPPA)
    filled = fit.bins.dropna(subset=["rh_mean"])
    np.testing.assert_allclose(filled["p_model"], fit.probability(filled["rh_mean"]))
    assert fit.bins.loc[fit.bins.n_days == 0, "p_model"].isna().all()


def test_days_without_passes_are_ignored():
    days = simulated_days(6)
    padded = pd.concat([days, pd.DataFrame({"n_passes": [0, 0], "n_squeal": [0, 0],
                                            "rh_percent": [3.0, 50.0]})])
    a, b = (fitting.fit_squeal_model(d, KAPPA) for d in (days, padded))
    assert (a.alpha, a.beta, a.n_days) == (b.alpha, b.beta, b.n_days)


def test_as_dict_is_json_ready_with_nulls_for_empty_bins():
    import json

    days = simulated_days(7)
    days = days[days.rh_percent >= 20.0]  # bins 0-10 and 10-20 empty
    fit = fitting.fit_squeal_model(days, KAPPA)
    out = fit.as_dict()
    text = fit.to_json()
    assert json.loads(text) == json.loads(json.dumps(out, allow_nan=False))
    assert json.loads(text)["bins"][0] == {"rh_lo": 0.0, "rh_hi": 10.0, "n_days": 0,
                                           "rh_mean": None, "p_mean": None, "ci_lo": None,
                                           "ci_hi": None, "p_model": None}
    assert out["n_days"] == len(days) == sum(b["n_days"] for b in out["bins"])
    assert out["n_squeal"] == int(days.n_squeal.sum())


def _days(n_passes, n_squeal, rh):
    return pd.DataFrame({"n_passes": n_passes, "n_squeal": n_squeal, "rh_percent": rh})


@pytest.mark.parametrize("days, fragment", [
    (_days([100, 100, 100, 100], [0, 0, 0, 0], [10, 20, 30, 40]), "no squeal events"),
    (_days([100, 100, 100, 100], [100, 100, 100, 100], [10, 20, 30, 40]), "every one"),
    (_days([100, 100, 100], [10, 20, 30], [50, 50, 50]), "same relative humidity"),
    (_days([100, 100, 100], [10, 20, 30], [15, 16, 55]), "only 1 humidity bin"),
    (_days([100, 100], [10, 20], [15, 55]), "only 0 humidity bin"),
    (_days([], [], []), "no days"),
    (_days([100] * 7, [0, 0, 0, 0, 0, 0, 30], [15, 16, 35, 36, 55, 56, 95]),
     r"only 0 humidity bin\(s\) \(10 %RH wide\) with both squealing and quiet passes"),
])
@pytest.mark.parametrize("method", fitting.METHODS)
def test_unfittable_data_is_a_one_line_user_error(days, fragment, method):
    with pytest.raises(SquealError, match=fragment) as err:
        fitting.fit_squeal_model(days, KAPPA, method=method)
    assert "\n" not in str(err.value)


def test_other_user_errors():
    days = simulated_days(8)
    with pytest.raises(SquealError, match="unknown fit method"):
        fitting.fit_squeal_model(days, KAPPA, method="lsq")
    with pytest.raises(SquealError, match="mu slope is 0"):
        fitting.fit_squeal_model(days, KAPPA, mu_slope_per_rh_percent=0.0)
    with pytest.raises(SquealError, match="lacks column"):
        fitting.fit_squeal_model(days.drop(columns="n_squeal"), KAPPA)


def test_two_usable_bins_are_refused_and_three_fit():
    # Two bins: an exact fit with no residual, no interval and R^2 = 1 by construction.
    two = _days([1000] * 4, [20, 22, 50, 52], [15, 16, 85, 86])
    with pytest.raises(SquealError, match="only 2 humidity bin"):
        fitting.fit_squeal_model(two, KAPPA)
    fit = fitting.fit_squeal_model(_days([1000] * 6, [20, 23, 31, 35, 50, 52],
                                         [15, 16, 45, 46, 85, 86]), KAPPA)
    assert fit.alpha_ci is not None and fit.alpha_ci[0] < fit.alpha < fit.alpha_ci[1]


def test_parameter_recovery_and_summary():
    rec = recovery.parameter_recovery(lambda s: simulated_days(s, n_days=200), 4, KAPPA, seed=10)
    assert len(rec) == 8 and set(rec.method) == set(fitting.METHODS)
    result = recovery.recovery_summary(rec, ALPHA, BETA)
    summary = result.to_frame()
    assert "beta_coverage_days" in str(result.summary())
    assert "<table" in result._repr_html_()
    assert json.loads(result.to_json())["methods"]["mle"]["n_campaigns"] == 4
    assert summary.loc["mle", "n_campaigns"] == 4
    assert abs(summary.loc["mle", "beta_bias"]) < 0.2
    assert 0.0 <= summary.loc["bins", "alpha_coverage"] <= 1.0
    # no dates: the fit's own intervals are the independent-days ones
    np.testing.assert_allclose(rec["alpha_lo"], rec["alpha_lo_days"])
    far = recovery.recovery_summary(rec, ALPHA + 10.0, BETA).to_frame()
    assert far.loc["mle", "alpha_coverage"] == 0.0


def dated(days: pd.DataFrame, start: str = "2017-01-01") -> pd.DataFrame:
    return days.assign(date=pd.date_range(start, periods=len(days), freq="D"))


def test_intervals_come_from_a_month_jackknife_when_days_carry_dates():
    days = dated(simulated_days(11, n_days=365, sd_mu=0.01))
    for method in fitting.METHODS:
        fit = fitting.fit_squeal_model(days, KAPPA, method=method, interval="month")
        assert fit.n_months == 12 and "jackknife over 12 calendar months" in fit.se_method
        undated = fitting.fit_squeal_model(days.drop(columns="date"), KAPPA, method=method)
        assert undated.se_method == "independent days" and undated.n_months == 0
        assert (fit.alpha, fit.beta) == (undated.alpha, undated.beta)
        half = stats.t.ppf(0.975, 11) * math.sqrt(fit.covariance[0, 0])
        assert fit.alpha_ci == pytest.approx((fit.alpha - half, fit.alpha + half))


@pytest.mark.parametrize("method", fitting.METHODS)
def test_jackknife_and_formulas_agree_on_average_for_independent_days(method):
    ratios = []
    for seed in range(20):
        fit = fitting.fit_squeal_model(dated(simulated_days(100 + seed, n_days=365,
                                                            sd_mu=0.01)), KAPPA, method=method)
        ratios.append(fit.covariance[1, 1] / fit.covariance_independent_days[1, 1])
    assert 0.75 < math.sqrt(np.mean(ratios)) < 1.33


def test_too_few_months_fall_back_to_independent_days():
    days = dated(simulated_days(12, n_days=120))
    assert fitting.fit_squeal_model(days, KAPPA).se_method == "independent days"


def test_month_jackknife_widens_intervals_for_persistent_scatter():
    rng = np.random.default_rng(13)
    n_days = 730
    # friction scatter that persists for weeks (AR(1), lag-one correlation 0.95)
    e = np.zeros(n_days)
    for i in range(1, n_days):
        e[i] = 0.95 * e[i - 1] + rng.normal(0.0, 0.03 * math.sqrt(1 - 0.95**2))
    rh = 65.0 + 20.0 * np.cos(2 * np.pi * np.arange(n_days) / 365.25) + rng.normal(0, 8, n_days)
    p = models.squeal_probability_complex(models.friction_from_humidity(rh) + e, ALPHA, BETA,
                                          KAPPA)
    n = rng.poisson(2100, n_days)
    days = dated(pd.DataFrame({"n_passes": n, "n_squeal": rng.binomial(n, p),
                               "rh_percent": np.clip(rh, 0, 100)}))
    for method in fitting.METHODS:
        fit = fitting.fit_squeal_model(days, KAPPA, method=method)
        widen = math.sqrt(fit.covariance[1, 1] / fit.covariance_independent_days[1, 1])
        assert widen > 1.3, (method, widen)


def test_mle_jackknife_estimates_are_the_refits_without_each_month():
    days = dated(simulated_days(14, n_days=240, sd_mu=0.01))
    month = jackknife.calendar_month_index(days)
    full = fitting.fit_squeal_model(days, KAPPA, method="mle")
    mu = models.friction_from_humidity(days["rh_percent"].to_numpy())
    est = jackknife.mle_fit_estimates(mu, days["n_passes"].to_numpy(float),
                                      days["n_squeal"].to_numpy(float), month, KAPPA,
                                      np.array([full.alpha, full.beta]))
    for g in (0, 3, 7):
        refit = fitting.fit_squeal_model(days[month != g].drop(columns="date"), KAPPA,
                                         method="mle")
        np.testing.assert_allclose(est[g], [refit.alpha, refit.beta], atol=1e-7)


def test_mle_jackknife_in_chunks_equals_all_at_once():
    days = dated(simulated_days(15, n_days=300, sd_mu=0.01))
    month = jackknife.calendar_month_index(days)
    full = fitting.fit_squeal_model(days, KAPPA, method="mle")
    args = (models.friction_from_humidity(days["rh_percent"].to_numpy()),
            days["n_passes"].to_numpy(float), days["n_squeal"].to_numpy(float), month, KAPPA,
            np.array([full.alpha, full.beta]))
    np.testing.assert_allclose(jackknife.mle_fit_estimates(*args, months_at_once=3),
                               jackknife.mle_fit_estimates(*args), rtol=1e-12)


def test_standard_errors_and_correlation_come_from_the_interval_covariance():
    days = dated(simulated_days(21, n_days=365, sd_mu=0.01))
    for method in fitting.METHODS:
        fit = fitting.fit_squeal_model(days, KAPPA, method=method)
        assert fit.alpha_se == pytest.approx(math.sqrt(fit.covariance[0, 0]))
        assert fit.beta_se == pytest.approx(math.sqrt(fit.covariance[1, 1]))
        corr = fit.covariance[0, 1] / math.sqrt(fit.covariance[0, 0] * fit.covariance[1, 1])
        assert fit.corr_alpha_beta == pytest.approx(corr)
        # the data fix an intercept and a slope in H: alpha and beta are nearly collinear
        assert fit.corr_alpha_beta < -0.95
        # the jackknife interval is estimate +- t_{0.975, groups-1} se (here independent
        # days, so the residuals' persistence asks for blocks of one day)
        assert fit.interval == "block" and fit.n_blocks == 365 and fit.block_days == 1
        half = stats.t.ppf(0.975, fit.n_blocks - 1) * fit.beta_se
        assert fit.beta_ci == pytest.approx((fit.beta - half, fit.beta + half))


def test_dispersion_is_pearson_chi2_of_daily_counts_for_both_methods():
    days = simulated_days(22, n_days=300, sd_mu=0.02)
    for method in fitting.METHODS:
        fit = fitting.fit_squeal_model(days, KAPPA, method=method)
        p = fit.probability(days["rh_percent"].to_numpy())
        n, y = days["n_passes"].to_numpy(float), days["n_squeal"].to_numpy(float)
        chi2 = np.sum((y - n * p) ** 2 / (n * p * (1 - p)))
        assert fit.dispersion == pytest.approx(chi2 / (len(days) - 2))
    mle = fitting.fit_squeal_model(days, KAPPA, method="mle")
    bins = fitting.fit_squeal_model(days, KAPPA, method="bins")
    # for the MLE it is the quasi-binomial scale; MLE minimises the deviance, not chi2, so the
    # bins fit can come out either side, but both see the scatter beyond binomial
    assert mle.dispersion > 1.5 and bins.dispersion > 1.5
    assert math.isnan(mle.dispersion_bin_means) and bins.dispersion_bin_means > 0


def test_summary_object_text_html_frame_and_truth():
    days = dated(simulated_days(23, n_days=365, sd_mu=0.01))
    fit = fitting.fit_squeal_model(days, KAPPA, method="mle")
    s = fit.summary(truth={"alpha": ALPHA, "beta": BETA})
    text = str(s)
    assert "std err" in text and "generating value" in text
    assert f"{fit.beta_se:.4f}" in text and f"{fit.corr_alpha_beta:.4f}" in text
    assert f"delete-one-block jackknife over {fit.n_blocks} blocks of {fit.block_days}" in text
    assert "joint 95 % region of (alpha, beta)" in text
    frame = s.to_frame()
    assert frame.loc["beta", "estimate"] == fit.beta
    assert frame.loc["alpha", "std err"] == pytest.approx(fit.alpha_se)
    assert frame.loc["beta", "generating value"] == BETA
    html = s._repr_html_()
    assert html.count("<table") == 3 and "generating value" in html
    # every field of as_dict() except the bins is in the one list FIT_FIELDS
    assert list(fit.as_dict()) == [f.key for f in fitting.FIT_FIELDS] + ["bins"]
    assert "generating value" not in str(fit.summary())


def test_independent_days_summary_warns_that_intervals_may_be_too_narrow():
    fit = fitting.fit_squeal_model(simulated_days(24, n_days=200), KAPPA)
    assert fit.se_method == "independent days"
    assert "likely too narrow" in str(fit.summary())


def test_vectorised_month_jackknife_matches_one_least_squares_fit_per_month():
    days = dated(simulated_days(25, n_days=400, sd_mu=0.02))
    rh, p = days["rh_percent"].to_numpy(), humiditybins.daily_squeal_fraction(days)
    edges = humiditybins.humidity_bin_edges(10.0)
    bin_d = humiditybins.humidity_bin_index(rh, edges)
    month = jackknife.calendar_month_index(days)
    full = fitting.fit_squeal_model(days, KAPPA)
    theta = np.array([full.alpha, full.beta])
    fast = jackknife.bins_fit_estimates(
        rh, p, bin_d, month, len(edges) - 1, KAPPA, 0.6, -0.0022, theta,
        refit=lambda rh_mean, p_mean: fitting.least_squares_bins(rh_mean, p_mean, KAPPA, 0.6,
                                                                  -0.0022, theta))
    for g in range(int(month.max()) + 1):
        keep = month != g
        bins = humiditybins.humidity_bins(days[keep])
        use = bins["n_days"] >= 2
        one = fitting.least_squares_bins(bins.loc[use, "rh_mean"].to_numpy(),
                                          bins.loc[use, "p_mean"].to_numpy(), KAPPA, 0.6,
                                          -0.0022, theta)
        np.testing.assert_allclose(fast[g], one, rtol=1e-8, atol=1e-10)


def test_mle_of_noise_free_counts_converges_to_the_generating_values():
    rh = np.linspace(5.0, 100.0, 3000)
    n = np.full(rh.size, 2000.0)
    days = pd.DataFrame({"n_passes": n, "rh_percent": rh, "n_squeal": n * fitting
                         .squeal_probability_fitted(rh, ALPHA, BETA, KAPPA)})
    fit = fitting.fit_squeal_model(days, KAPPA, method="mle")
    assert fit.alpha == pytest.approx(ALPHA, abs=1e-7)
    assert fit.beta == pytest.approx(BETA, abs=1e-7)


def _mle_both_ways(days):
    from squeal.stats import probit

    start = fitting._fit_bins(humiditybins.humidity_bins(days), KAPPA, 0.6, -0.0022)[0]
    mu = models.friction_from_humidity(days["rh_percent"].to_numpy(float), 0.6, -0.0022)
    x = np.sqrt(2.0) * np.column_stack([np.ones_like(mu), mu])
    glm = probit.glm_fit(x, days["n_passes"].to_numpy(float), days["n_squeal"].to_numpy(float),
                         -np.sqrt(2.0) * KAPPA, start)
    return fitting._fit_mle(days, KAPPA, 0.6, -0.0022, start), glm


@pytest.mark.parametrize("seed, n_days", [(1000, 1096), (1001, 1096), (1200, 365), (3, 40)])
def test_mle_by_fisher_scoring_is_statsmodels_glm(seed, n_days):
    """fitting._fit_mle (Fisher scoring, probit.quasi_binomial_fit) and probit.glm_fit
    (statsmodels' IRLS): the same estimates, quasi-binomial covariance and Pearson scale."""
    from squeal.studies import synthetic

    (theta, cov, scale), (theta_glm, cov_glm, scale_glm) = _mle_both_ways(
        synthetic.simulate_days(seed, n_days))
    assert np.max(np.abs(theta - theta_glm)) < 1e-10
    np.testing.assert_allclose(cov, cov_glm, rtol=1e-9)
    assert scale == pytest.approx(scale_glm, rel=1e-12)


def test_mle_of_expected_counts_by_fisher_scoring_and_by_glm():
    """Noise-free expected counts (the large-campaign limit): the GLM's IRLS stalls and its
    Newton fallback takes the covariance from the observed information, so only the estimates
    agree as closely; the covariances agree to 1e-3."""
    from squeal.studies import synthetic

    long = synthetic.simulate_days(999, 3000)
    mu = models.friction_from_humidity(long["rh_percent"].to_numpy())
    days = long[["n_passes", "rh_percent"]].assign(
        n_squeal=long["n_passes"] * synthetic.squeal_probability_per_pass(mu))
    (theta, cov, scale), (theta_glm, cov_glm, scale_glm) = _mle_both_ways(days)
    assert np.max(np.abs(theta - theta_glm)) < 1e-10
    np.testing.assert_allclose(cov, cov_glm, rtol=1e-3)
    assert scale == pytest.approx(scale_glm, rel=1e-10)


def test_mle_falls_back_to_the_glm_when_fisher_scoring_does_not_settle(monkeypatch):
    from squeal.stats import probit
    from squeal.studies import synthetic

    days = synthetic.simulate_days(1000, 365)
    glm = _mle_both_ways(days)[1]
    monkeypatch.setattr(probit, "fisher_scoring", lambda *a, **k: (np.zeros(2), math.nan))
    fallback = fitting._fit_mle(days, KAPPA, 0.6, -0.0022, np.array([1.0, -1.0]))
    assert np.max(np.abs(fallback[0] - glm[0])) < 1e-9


@pytest.mark.parametrize("dates", [
    pd.date_range("1969-12-20 13:00", periods=50, freq="17h"),
    pd.date_range("2017-01-01", periods=1096, freq="D").astype("datetime64[us]"),
    pd.to_datetime(["1950-03-04 23:59:59.999", "1949-12-31 00:00:01", "2020-02-29"],
                   format="ISO8601"),
])
def test_month_index_and_day_offsets_of_datetime64_are_those_of_pandas(dates):
    """jackknife.calendar_month_index and day_offsets take numpy's months and days of a
    tz-naive datetime64 column: the same numbers as the pandas calendar path they keep for
    other columns (here: the same dates as text)."""
    as_dates = pd.DataFrame({"date": pd.Series(dates)})
    as_text = pd.DataFrame({"date": pd.Series(dates).dt.strftime("%Y-%m-%dT%H:%M:%S.%f")})
    np.testing.assert_array_equal(jackknife.calendar_month_index(as_dates),
                                  jackknife.calendar_month_index(as_text))
    np.testing.assert_array_equal(jackknife.day_offsets(as_dates),
                                  jackknife.day_offsets(as_text))


def test_mle_starts_again_when_the_bins_estimate_is_far_from_the_maximum():
    """A one-year per-train campaign whose two wettest days squealed a lot: its bins estimate
    (beta about -32) is so far from the likelihood's maximum that Fisher scoring from it ran
    away (a singular information, then a traceback); from the constant rate it converges."""
    from squeal.studies import coverage

    design, n_days = coverage.site_designs(
        3, 0, 1.0, synthetic.CampaignDesign(speed_per="train"))["S01"]
    days = synthetic.simulate_days(108, n_days, design=design)
    assert fitting.fit_squeal_model(days, KAPPA, method="bins", interval="days").beta < -20
    for interval in fitting.INTERVALS:
        fit = fitting.fit_squeal_model(days, KAPPA, method="mle", interval=interval)
        assert -4.0 < fit.beta < -1.0 and fit.interval == interval
