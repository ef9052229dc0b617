"""squeal.stats.rivals and ``squeal compare``: each rival's likelihood recomputed independently,
nesting, known-truth recovery, the table and its findings."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest
from cli_runner import simulate_campaign, squeal
from scipy.special import ndtr

from squeal import models
from squeal.paper import paper_value
from squeal.stats import rivals
from squeal.studies import synthetic

KAPPA = float(models.speed_ratio_kappa(paper_value("mean_speed_kmh"),
                                       paper_value("sd_speed_kmh")))
MU0, MU1 = paper_value("mu_intercept"), paper_value("mu_slope_per_rh_percent")


def lbinom(n, k):
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def binomial_ll(n, k, p) -> float:
    return sum(lbinom(a, b) + b * math.log(c) + (a - b) * math.log1p(-c)
               for a, b, c in zip(n, k, p, strict=True))


def beta_binomial_ll(n, k, p, rho) -> float:
    """log C(n,k) + log B(k+a, n-k+b) - log B(a, b), a = p(1-rho)/rho, b = (1-p)(1-rho)/rho."""
    def lbeta(x, y):
        return math.lgamma(x) + math.lgamma(y) - math.lgamma(x + y)
    total = 0.0
    for a_n, a_k, a_p in zip(n, k, p, strict=True):
        a, b = a_p * (1 - rho) / rho, (1 - a_p) * (1 - rho) / rho
        total += lbinom(a_n, a_k) + lbeta(a_k + a, a_n - a_k + b) - lbeta(a, b)
    return total


@pytest.fixture(scope="module")
def standin():
    return synthetic.simulate_days(seed=4, n_days=500)


@pytest.fixture(scope="module")
def fits(standin):
    return rivals.fit_rivals(standin, KAPPA)


def test_every_rivals_log_likelihood_matches_an_independent_recomputation(standin, fits):
    n, k = standin["n_passes"].tolist(), standin["n_squeal"].tolist()
    rh = standin["rh_percent"].to_numpy()
    for name, fit in fits.items():
        par = fit.params
        if name in ("complex", "complex_bins", "beta_binomial"):
            p = ndtr(math.sqrt(2) * (par["alpha"] + par["beta"] * (MU0 + MU1 * rh) - KAPPA))
        elif name == "constant":
            p = np.full(len(rh), par["p"])
        elif name == "probit":
            p = ndtr(par["a"] + par["b_per_rh_percent"] * rh)
        elif name == "logistic":
            p = 1 / (1 + np.exp(-(par["a"] + par["b_per_rh_percent"] * rh)))
        else:
            mu = MU0 + MU1 * rh
            p = ndtr(math.sqrt(2) * (par["alpha"] + par["beta"] * mu - par["gamma"] / mu - KAPPA))
        expected = (beta_binomial_ll(n, k, p, par["rho"]) if name == "beta_binomial"
                    else binomial_ll(n, k, p))
        assert fit.log_likelihood(standin) == pytest.approx(expected, rel=1e-9), name


def test_complex_model_is_a_probit_in_h(fits, standin):
    c, p = fits["complex"], fits["probit"]
    assert c.log_likelihood(standin) == pytest.approx(p.log_likelihood(standin), abs=1e-6)
    a, b = c.params["alpha"], c.params["beta"]
    assert p.params["b_per_rh_percent"] == pytest.approx(math.sqrt(2) * b * MU1, rel=1e-6)
    assert p.params["a"] == pytest.approx(math.sqrt(2) * (a + b * MU0 - KAPPA), rel=1e-6)


def test_nested_models_fit_at_least_as_well(fits, standin):
    ll = {n: f.log_likelihood(standin) for n, f in fits.items()}
    assert ll["curvature"] >= ll["complex"] - 1e-6
    assert ll["beta_binomial"] >= ll["complex"] - 1e-6
    assert ll["complex"] >= ll["complex_bins"] - 1e-6  # the MLE maximises this likelihood
    assert ll["complex"] > ll["constant"]


def test_beta_binomial_absorbs_the_standins_overdispersion(fits, standin):
    assert fits["complex"].dispersion(standin) > 1.5
    assert fits["beta_binomial"].dispersion(standin) == pytest.approx(1.0, abs=0.2)


def test_curvature_recovers_a_known_gamma():
    rng = np.random.default_rng(3)
    rh = rng.uniform(20, 100, 3000)
    n = np.full(rh.size, 2000)
    alpha, beta, gamma = 1.6, -1.6, 0.1
    mu = MU0 + MU1 * rh
    p = ndtr(math.sqrt(2) * (alpha + beta * mu - gamma / mu - KAPPA))
    days = pd.DataFrame({"n_passes": n, "n_squeal": rng.binomial(n, p), "rh_percent": rh})
    fit = rivals.fit_curvature(days, KAPPA)
    se = np.sqrt(np.diag(fit.extra["covariance"]))
    assert abs(fit.params["gamma"] - gamma) < 4 * se[2]
    assert se[2] < 0.1  # informative, not just wide


def test_beta_binomial_recovers_a_known_rho():
    rng = np.random.default_rng(7)
    rh = rng.uniform(10, 100, 1500)
    n = rng.integers(1500, 2500, rh.size)
    rho = 2e-3
    p = ndtr(math.sqrt(2) * (1.19 - 1.2 * (MU0 + MU1 * rh) - KAPPA))
    a, b = p * (1 - rho) / rho, (1 - p) * (1 - rho) / rho
    k = rng.binomial(n, rng.beta(a, b))
    days = pd.DataFrame({"n_passes": n, "n_squeal": k, "rh_percent": rh})
    fit = rivals.fit_beta_binomial(days, KAPPA)
    assert fit.params["rho"] == pytest.approx(rho, rel=0.2)
    assert fit.params["alpha"] == pytest.approx(1.19, abs=0.1)


def test_comparison_table_and_findings(standin):
    c = rivals.compare_rivals(standin, KAPPA)
    t = c.to_frame()
    assert list(t.index) == list(rivals.RIVALS)
    assert t["delta_aic"].min() == 0.0
    assert t.loc["constant", "holdout_gain"] == pytest.approx(0.0, abs=1e-9)
    assert t.loc["complex", "holdout_gain"] > 0
    assert np.isnan(t.loc["beta_binomial", "qaic"])  # QAIC ranks binomial rivals only
    text = str(c)
    assert "probit in H" in text and "does not separate them" in text
    assert any("the same model" in s for s in c.findings())
    assert c.holdout_from == f"{rivals.default_holdout_from(standin):%Y-%m-%d}"
    assert 0.3 < c.n_days_holdout / c.n_days < 0.36
    assert "<table" in c._repr_html_()


def test_aic_study_and_win_shares():
    study = rivals.aic_winners(lambda s: synthetic.simulate_days(seed=s, n_days=200), 3,
                               KAPPA, seed=10, holdout_from=False)
    assert set(study["seed"]) == {10, 11, 12}
    shares = rivals.win_shares(study, "aic")
    assert shares.sum() == pytest.approx(1.0)
    binomial = rivals.win_shares(study, "qaic", among=["complex", "constant", "logistic",
                                                       "curvature"])
    assert binomial.sum() == pytest.approx(1.0) and binomial["constant"] == 0.0


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("campaign"), seed=2, years=1)


def test_squeal_compare_prints_the_table(campaign):
    args = ("--passes", campaign / "passes.parquet", "--weather", campaign / "weather.csv")
    status, stdout, err = squeal("compare", *args)
    assert status == 0, err
    assert "SYNTHETIC" in stdout
    for label in rivals.RIVAL_LABELS.values():
        assert label in stdout
    status, stdout, err = squeal("compare", *args, "--json", "--holdout-from", "2017-07-01")
    assert status == 0, err
    out = json.loads(stdout)
    assert out["holdout_from"] == "2017-07-01" and out["synthetic_input"] is True
    assert [m["model"] for m in out["models"]] == list(rivals.RIVALS)
    assert {"log_likelihood", "aic", "dispersion", "holdout_gain", "r2_bins"} <= set(
        out["models"][0])


def test_squeal_compare_errors_are_one_line(campaign):
    args = ("--passes", campaign / "passes.parquet", "--weather", campaign / "weather.csv")
    status, stdout, err = squeal("compare", *args, "--holdout-from", "2030-01-01")
    assert status == 2 and stdout == "" and err.count("\n") == 1 and "leaves no days" in err


def test_beta_binomial_gradient_is_the_derivative_of_its_log_likelihood(standin):
    """rivals.beta_binomial_ll_gradient against central differences of beta_binomial_logpmf,
    at the fitted point and away from it, for a large and a tiny rho."""
    n, k = standin["n_passes"].to_numpy(float), standin["n_squeal"].to_numpy(float)
    mu = MU0 + MU1 * standin["rh_percent"].to_numpy(float)

    def ll(theta):
        p = ndtr(math.sqrt(2) * (theta[0] + theta[1] * mu - KAPPA))
        return float(np.sum(rivals.beta_binomial_logpmf(k, n, p, 1 / (1 + np.exp(-theta[2])))))

    for theta in ([1.2, -1.2, -7.0], [1.0, -0.9, -4.0], [1.3, -1.4, -12.0]):
        theta = np.array(theta)
        eta = math.sqrt(2) * (theta[0] + theta[1] * mu - KAPPA)
        grad = rivals.beta_binomial_ll_gradient(
            k, n, ndtr(eta), math.sqrt(2) * models.standard_normal_pdf(eta), mu,
            1 / (1 + np.exp(-theta[2])))
        # steps: logit rho needs a larger one, the log-likelihood changing little with it
        numeric = [(ll(theta + h * e) - ll(theta - h * e)) / (2 * h)
                   for h, e in zip((1e-5, 1e-5, 1e-3), np.eye(3), strict=True)]
        assert grad == pytest.approx(numeric, rel=1e-5, abs=1e-4)


def test_beta_binomial_fit_is_never_below_the_binomial_it_nests():
    """On campaigns without friction scatter (rho -> 0) the beta-binomial maximum is at least
    the binomial one. With BFGS's forward-difference gradient it stopped early on some (seed
    2005: 0.0009 below, seed 2000: 0.055 below the analytic-gradient optimum)."""
    design = synthetic.CampaignDesign()
    calm = dataclasses.replace(design, contamination_sd=0.0, rain_friction_drop=0.0,
                               rail_temperature_sd=0.0, traffic_mix_sd=0.0)
    for seed, at_least in ((2005, -4038.83), (2000, -4033.36)):
        days = synthetic.simulate_days(seed, 1096, design=calm)
        fits = rivals.fit_rivals(days, KAPPA, names=("complex", "beta_binomial"))
        ll = {name: fit.log_likelihood(days) for name, fit in fits.items()}
        assert ll["beta_binomial"] >= ll["complex"] - 1e-9
        assert ll["beta_binomial"] >= at_least
