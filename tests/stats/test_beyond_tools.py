"""The speed-threshold check (squeal.stats.speedthreshold, ``squeal check-speed``), the
overdispersion
intervals (squeal.stats.overdispersion) and the eq (14) re-expression (squeal.stats.diagnostics)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from cli_runner import help_text, simulate_campaign, squeal
from scipy.special import ndtr

from squeal import models
from squeal.paper import paper_value
from squeal.stats import diagnostics, fitting, overdispersion, speedthreshold
from squeal.studies import synthetic

MU0, MU1 = paper_value("mu_intercept"), paper_value("mu_slope_per_rh_percent")
#: The paper's eq (16) and sigma_V, written out.
AT_PAPER = models.PAPER_MODEL.replace(alpha=1.19, beta=-1.20, sd_speed_kmh=14.3)
KAPPA = float(models.speed_ratio_kappa(paper_value("mean_speed_kmh"),
                                       paper_value("sd_speed_kmh")))


def test_probit_fit_agrees_with_statsmodels():
    from statsmodels.discrete.discrete_model import Probit

    rng = np.random.default_rng(1)
    v, h = rng.normal(37, 14, 6000), rng.uniform(0, 100, 6000)
    y = rng.normal(size=v.size) < 3.0 - 0.2 * v + 0.02 * h
    x = np.column_stack([np.ones_like(v), v, h])
    c, cov = speedthreshold.probit_fit(y, x)
    ref = Probit(y.astype(float), x).fit(disp=False)
    np.testing.assert_allclose(c, ref.params, rtol=1e-5)
    np.testing.assert_allclose(cov, ref.cov_params(), rtol=1e-3)


def literal_passes(n=200_000, scatter_sd=0.0, seed=0):
    rng = np.random.default_rng(seed)
    v = rng.normal(37.2, 14.3, n)
    h = rng.uniform(10, 100, n)
    mu = MU0 + MU1 * h + scatter_sd * rng.standard_normal(n)
    squeal = v < models.threshold_speed_kmh(mu, AT_PAPER)
    return v, squeal, h


def test_the_literal_model_passes_the_check():
    v, s, h = literal_passes(scatter_sd=0.0)
    check = speedthreshold.check_speed_threshold(v, s, h, 1.19, -1.20, 14.3)
    assert check.share_squeal_above == 0.0
    assert check.v_star_min_kmh == pytest.approx(float(models.threshold_speed_kmh(
        MU0 + MU1 * h.min(), AT_PAPER)))
    # a sharp threshold: the probit's transition is far narrower than the speed spread
    assert check.transition_width_kmh < 0.2


def test_friction_scatter_blurs_the_threshold_but_keeps_its_slope():
    v, s, h = literal_passes(scatter_sd=0.03, n=300_000, seed=2)
    check = speedthreshold.check_speed_threshold(v, s, h, 1.19, -1.20, 14.3)
    assert 0.0 < check.share_squeal_above < 0.2
    # width about sqrt2 sigma_V |beta| sd(e)
    assert check.transition_width_kmh == pytest.approx(math.sqrt(2) * 14.3 * 1.2 * 0.03,
                                                       rel=0.1)
    se = check.probit["se_per_rh_percent"] / abs(check.probit["per_kmh"])
    assert abs(check.threshold_slope_kmh_per_rh - check.model_threshold_slope_kmh_per_rh) < 4 * se


def test_a_site_where_squeal_ignores_the_threshold_fails_it():
    rng = np.random.default_rng(3)
    v, h = rng.normal(37.2, 14.3, 100_000), rng.uniform(10, 100, 100_000)
    s = rng.random(v.size) < 0.05  # squeal at every speed alike
    check = speedthreshold.check_speed_threshold(v, s, h, 1.19, -1.20, 14.3)
    assert check.share_squeal_above > 0.8
    assert check.transition_width_kmh > 100.0


def test_rh_of_each_pass():
    weather = pd.DataFrame({"date": pd.to_datetime(["2020-01-01", "2020-01-03"]),
                            "rh_percent": [40.0, 60.0]})
    day = (pd.to_datetime(["2020-01-03", "2020-01-02", "2020-01-01"])
           - pd.Timestamp("1970-01-01")).days.to_numpy()
    rh = speedthreshold.rh_of_each_pass(day, weather)
    assert rh[0] == 60.0 and math.isnan(rh[1]) and rh[2] == 40.0


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("campaign"), seed=8, years=0.25)


def test_squeal_check_speed(campaign, tmp_path):
    args = ("--passes", campaign / "passes.parquet", "--weather", campaign / "weather.csv",
            "--tz", "Australia/Adelaide")
    status, stdout, err = squeal("check-speed", *args)
    assert status == 0, err
    assert "by construction" in stdout and "squealing passes faster than V*(H)" in stdout
    status, stdout, err = squeal("check-speed", *args, "--alpha", "1.19", "--beta", "-1.2",
                                 "--json")
    assert status == 0, err
    out = json.loads(stdout)
    assert out["alpha"] == 1.19 and out["alpha_beta"] == "given"
    assert out["synthetic_input"] is True and 0 <= out["share_squeal_above"] < 0.2
    status, stdout, err = squeal("check-speed", *args, "--alpha", "1.19")
    assert status == 2 and err.count("\n") == 1 and "both --alpha and --beta" in err


def test_interval_table_on_overdispersed_days():
    days = synthetic.simulate_days(seed=6, n_days=400)
    t = overdispersion.interval_table(days, KAPPA)
    assert list(t.index) == list(overdispersion.INTERVALS)
    phi = t.attrs["dispersion"]
    assert phi > 1.5
    assert t.loc["quasi_binomial", "se_beta"] == pytest.approx(
        t.loc["binomial", "se_beta"] * math.sqrt(phi), rel=1e-9)
    assert t.loc["beta_binomial", "se_beta"] > 1.2 * t.loc["binomial", "se_beta"]
    # the jackknife is squeal.stats.fitting's own MLE interval, the data-chosen block jackknife
    # squeal fit reports
    fit = fitting.fit_squeal_model(days, KAPPA, method="mle")
    assert fit.interval == "block" and t.attrs["n_blocks"] == fit.n_blocks
    assert (t.loc["jackknife", "beta_lo"], t.loc["jackknife", "beta_hi"]) == pytest.approx(
        fit.beta_ci)
    study = overdispersion.coverage_study(lambda s: synthetic.simulate_days(seed=s, n_days=200),
                                          3, KAPPA, 1.19, -1.20, seed=40)
    summary = overdispersion.coverage_summary(study, 1.19, -1.20)
    assert set(summary["n_campaigns"]) == {3.0}
    assert summary["coverage_beta"].between(0, 1).all()


def test_friction_line_reexpression_keeps_the_curve_in_h():
    h = np.linspace(0, 100, 11)
    a, b = diagnostics.reexpress_for_friction_line(1.19, -1.20, MU0, MU1, 0.55, MU1 * 1.2)
    before = ndtr(math.sqrt(2) * (1.19 - 1.20 * (MU0 + MU1 * h) - KAPPA))
    after = ndtr(math.sqrt(2) * (a + b * (0.55 + 1.2 * MU1 * h) - KAPPA))
    np.testing.assert_allclose(after, before, rtol=1e-12)
    table = diagnostics.friction_slope_sensitivity(1.19, -1.20, [-0.2, 0.0, 0.2], MU0, MU1)
    assert np.allclose(table["beta_times_slope"], -1.20 * MU1)
    assert table["beta"].tolist() == pytest.approx([-1.5, -1.2, -1.0])


@pytest.mark.parametrize("command", ["check-speed", "compare"])
def test_one_site_commands_refuse_network_options_and_clashing_outputs(campaign, command):
    args = ("--passes", campaign / "passes.parquet", "--weather", campaign / "weather.csv")
    for network_option in (("--by", "site"), ("--sites", "sites.csv"), ("--engine", "duckdb")):
        status, stdout, err = squeal(command, *args, *network_option)
        assert status == 2 and stdout == "" and err.count("\n") == 1
        assert f"{command}: unrecognized arguments: {' '.join(network_option)}" in err
    listed = help_text(command)  # the help lists only what the command accepts
    assert "--passes" in listed and not any(o in listed for o in ("--by", "--sites", "--engine"))
    status, stdout, err = squeal(command, *args, "--lenient", "--rejects",
                                 campaign / "weather.csv")
    assert status == 2 and stdout == "" and err.count("\n") == 1
    assert (campaign / "weather.csv").read_text().startswith("date")  # input not damaged
    status, stdout, err = squeal(command, *args, "--max-speed-kmh", "30")
    assert status == 2 and "speed" in err and err.count("\n") == 1
