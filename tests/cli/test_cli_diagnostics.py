"""``squeal fit``'s likelihood diagnostics and ``--holdout-from``, recomputed independently from
``squeal days`` output (pandas and math only, not squeal's own functions), and
``squeal.stats.diagnostics`` on small hand-made tables."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from cli_runner import simulate_campaign, squeal

from squeal.stats import diagnostics, fitting

HOLDOUT_FROM = "2017-09-01"


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("campaign"), seed=5, years=1)


def site(folder: Path):
    return ("--passes", folder / "passes.parquet", "--weather", folder / "weather.csv",
            "--tz", "Australia/Adelaide")


@pytest.fixture(scope="module")
def days(campaign, tmp_path_factory) -> pd.DataFrame:
    path = tmp_path_factory.mktemp("days") / "days.csv"
    status, _, err = squeal("days", *site(campaign), "--out", path)
    assert status == 0, err
    return pd.read_csv(path, parse_dates=["date"])


def independent_log_likelihood(n, k, p) -> float:
    """sum log C(n,k) + k log p + (n-k) log(1-p), with math.lgamma."""
    total = 0.0
    for n_d, k_d, p_d in zip(n, k, p, strict=True):
        total += (math.lgamma(n_d + 1) - math.lgamma(k_d + 1) - math.lgamma(n_d - k_d + 1)
                  + k_d * math.log(p_d) + (n_d - k_d) * math.log1p(-p_d))
    return total


def model_p(out: dict, rh) -> list[float]:
    """P = 1/2[1 + erf(alpha + beta mu(H) - kappa)] at the reported values, with math.erf."""
    return [0.5 * (1.0 + math.erf(out["alpha"] + out["beta"] * (
        out["mu_intercept"] + out["mu_slope_per_rh_percent"] * h) - out["kappa"])) for h in rh]


def fit_json(*args) -> dict:
    status, stdout, err = squeal("fit", *args, "--json")
    assert status == 0, err
    return json.loads(stdout)


@pytest.mark.parametrize("method", ["bins", "mle"])
def test_ll_aic_dispersion_match_a_recomputation_from_squeal_days(campaign, days, method):
    out = fit_json(*site(campaign), "--method", method)
    n, k = days["n_passes"].to_numpy(), days["n_squeal"].to_numpy()
    p = np.array(model_p(out, days["rh_percent"]))
    ll = independent_log_likelihood(n, k, p)
    chi2 = float(np.sum((k - n * p) ** 2 / (n * p * (1 - p))))
    assert out["n_days"] == len(days)
    assert out["log_likelihood"] == pytest.approx(ll, rel=1e-6)
    assert out["aic"] == pytest.approx(4.0 - 2.0 * ll, rel=1e-6)
    assert out["dispersion"] == pytest.approx(chi2 / (len(days) - 2), rel=1e-5)
    # the stand-in's friction scatter makes days scatter more than binomially
    assert out["dispersion"] > 1.2


def test_mle_dispersion_is_the_fits_quasi_binomial_scale(campaign):
    # squeal.stats.fitting's MLE fit estimates its scale as Pearson chi^2 / df: the same number.
    from squeal.analysis import site as site_analysis

    out = fit_json(*site(campaign), "--method", "mle")
    analysis = site_analysis.analyse_site(campaign / "passes.parquet", campaign / "weather.csv",
                                          methods=("mle",), tz="Australia/Adelaide")
    fit = analysis.fits["mle"]
    assert out["dispersion"] == pytest.approx(fit.dispersion, rel=1e-6)
    # ... which is statsmodels' quasi-binomial scale of the GLM
    days = analysis.table.days
    _, _, scale = fitting._fit_mle(days, fit.kappa, 0.6, -0.0022, [fit.alpha, fit.beta])
    assert fit.dispersion == pytest.approx(scale, rel=1e-6)


@pytest.mark.parametrize("method", ["bins", "mle"])
def test_holdout_matches_a_recomputation_from_squeal_days(campaign, days, method):
    out = fit_json(*site(campaign), "--method", method, "--holdout-from", HOLDOUT_FROM)
    cut = pd.Timestamp(HOLDOUT_FROM)
    train, test = days[days["date"] < cut], days[days["date"] >= cut]
    h = out["holdout"]
    assert h["from"] == HOLDOUT_FROM
    assert h["n_days"] == len(test) and out["n_days"] == len(train)
    assert out["n_squeal"] == int(train["n_squeal"].sum())
    n, k = test["n_passes"].to_numpy(), test["n_squeal"].to_numpy()
    ll = independent_log_likelihood(n, k, model_p(out, test["rh_percent"]))
    rate = train["n_squeal"].sum() / train["n_passes"].sum()
    ll_constant = independent_log_likelihood(n, k, [rate] * len(test))
    assert h["log_likelihood"] == pytest.approx(ll, rel=1e-6)
    assert h["log_likelihood_constant"] == pytest.approx(ll_constant, rel=1e-9)
    # the training fit's own diagnostics are on the training days
    p_train = model_p(out, train["rh_percent"])
    assert out["log_likelihood"] == pytest.approx(independent_log_likelihood(
        train["n_passes"], train["n_squeal"], p_train), rel=1e-6)
    # humidity carries information about unseen days on the stand-in
    assert h["log_likelihood"] > h["log_likelihood_constant"]


def test_holdout_text_and_plot(campaign, tmp_path):
    fig = tmp_path / "fit.png"
    status, stdout, err = squeal("fit", *site(campaign), "--holdout-from", HOLDOUT_FROM,
                                 "--plot", fig)
    assert status == 0, err
    assert "held out: " in stdout and f"from {HOLDOUT_FROM} on" in stdout
    assert "log-likelihood" in stdout and "AIC" in stdout and "dispersion" in stdout
    assert fig.stat().st_size > 10_000


@pytest.mark.parametrize("date, message", [
    ("2017-13-01", "not a date YYYY-MM-DD"),
    ("1.9.2017", "not a date YYYY-MM-DD"),
    ("2010-01-01", "no days before 2010-01-01"),
    ("2030-01-01", "no days from 2030-01-01 on"),
])
def test_bad_holdout_dates_are_one_line_errors(campaign, date, message):
    status, stdout, err = squeal("fit", *site(campaign), "--holdout-from", date)
    assert status == 2 and stdout == ""
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_diagnostics_on_a_hand_made_table():
    days = pd.DataFrame({"date": pd.to_datetime(["2020-01-01", "2020-01-02", "2020-01-03"]),
                         "n_passes": [100, 200, 100], "n_squeal": [3, 8, 9]})
    p = np.array([0.03, 0.04, 0.05])
    ll = independent_log_likelihood(days["n_passes"], days["n_squeal"], p)
    d = diagnostics.likelihood_diagnostics(days, p)
    assert d.log_likelihood == pytest.approx(ll, rel=1e-12)
    assert d.aic == pytest.approx(4 - 2 * ll)
    chi2 = (3 - 3) ** 2 / (3 * .97) + (8 - 8) ** 2 / (8 * .96) + (9 - 5) ** 2 / (5 * .95)
    assert d.dispersion == pytest.approx(chi2 / 1)
    train, test = diagnostics.split_at_date(days, "2020-01-03")
    assert list(train["n_squeal"]) == [3, 8] and list(test["n_squeal"]) == [9]
    score = diagnostics.holdout_score(train, test, [0.05], "2020-01-03")
    assert score.rate_constant == pytest.approx(11 / 300)
    assert score.gain > 0
    with pytest.raises(Exception, match="one model probability per day"):
        diagnostics.log_likelihood(days, [0.1, 0.2])
    with pytest.raises(Exception, match="within 0-1"):
        diagnostics.log_likelihood(days, [0.1, 0.2, 1.5])


def test_calibration_table_groups_days_by_predicted_p():
    rng = np.random.default_rng(0)
    p = np.linspace(0.01, 0.1, 200)
    n = np.full(200, 2000)
    days = pd.DataFrame({"n_passes": n, "n_squeal": rng.binomial(n, p)})
    table = diagnostics.calibration_table(days, p, n_groups=5)
    assert list(table["n_days"]) == [40] * 5
    assert np.all(np.diff(table["p_predicted"]) > 0)
    # a calibrated model: every group's interval holds its predicted P
    assert np.all((table["ci_lo"] < table["p_predicted"]) & (table["p_predicted"]
                                                               < table["ci_hi"]))


def test_binomial_logpmf_is_bit_for_bit_scipys():
    """diagnostics.binomial_logpmf: scipy's own formula where the counts are whole (the same
    bits as stats.binom.logpmf), scipy itself for fractional or impossible counts."""
    from scipy import stats

    rng = np.random.default_rng(12)
    n = rng.integers(0, 3000, 500).astype(float)
    k = np.floor(rng.uniform(0, 1, 500) * (n + 1))
    p = rng.uniform(0, 1, 500)
    p[:5] = [0.0, 1.0, 1e-300, 0.5, 1 - 1e-16]
    np.testing.assert_array_equal(diagnostics.binomial_logpmf(k, n, p),
                                  stats.binom.logpmf(k, n, p))
    for k_odd in (k + 0.5, k - n - 1.0):  # fractional; below 0
        np.testing.assert_array_equal(diagnostics.binomial_logpmf(k_odd, n, p),
                                      stats.binom.logpmf(k_odd, n, p))


def test_bin_means_t_quantile_is_bit_for_bit_scipys_t_ppf():
    from scipy import special, stats

    df = np.arange(1, 2000)
    for q in (0.975, 0.95, 0.995, 0.6):
        np.testing.assert_array_equal(special.stdtrit(df, q), stats.t.ppf(q, df))
