"""squeal.studies.recovery: the large-campaign limit, the R^2 sensitivity and interval widening."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from squeal import models
from squeal.stats import fitting
from squeal.studies import recovery, synthetic

DESIGN = synthetic.CampaignDesign()
KAPPA = float(models.speed_ratio_kappa(DESIGN.mean_speed_kmh, DESIGN.sd_speed_kmh))


def test_large_campaign_limit_fits_the_expected_counts():
    limit = recovery.large_campaign_limit(DESIGN, KAPPA, 1500, seed=4)
    for fit in limit.values():
        # the expected counts carry no sampling noise: a near-perfect, if biased, fit
        assert fit.r2_pearson > 0.999
        assert abs(fit.alpha - DESIGN.alpha) < 0.1 and abs(fit.beta - DESIGN.beta) < 0.2
    days = synthetic.simulate_days(seed=4, n_days=1500, design=DESIGN)
    assert limit["mle"].n_passes == int(days["n_passes"].sum())


def test_scaled_scatter_design_multiplies_only_the_scatter_terms():
    d = recovery.scaled_scatter_design(DESIGN, 3.0)
    for name in recovery.SCATTER_FIELDS:
        assert getattr(d, name) == pytest.approx(3.0 * getattr(DESIGN, name))
    assert (d.alpha, d.beta, d.mean_speed_kmh) == (DESIGN.alpha, DESIGN.beta,
                                                    DESIGN.mean_speed_kmh)


def test_interval_widening_is_the_median_width_ratio():
    runs = pd.DataFrame({"method": ["bins"] * 3, "beta_lo": [0, 0, 0], "beta_hi": [2, 3, 4],
                         "beta_lo_days": [0, 0, 0], "beta_hi_days": [1, 1, 1]})
    assert recovery.interval_widening(runs)["bins"] == 3.0


def test_probit_slope_attenuation():
    assert recovery.probit_slope_attenuation(-1.2, 0.0) == 1.0
    assert recovery.probit_slope_attenuation(-1.2, 0.1) == pytest.approx(
        1 / math.sqrt(1 + 2 * 1.44 * 0.01))


def test_r2_distribution_figure_draws_both_panels():
    import matplotlib

    matplotlib.use("Agg")
    from squeal import plotting

    table = pd.DataFrame({"scale": [1.0, 2.0], "median": [0.99, 0.9], "p05": [0.97, 0.8],
                          "p95": [0.995, 0.95]})
    fig = plotting.plot_r2_distribution({"a": [0.99, 0.98], "b": [0.9, 0.95]}, table, 0.87,
                                        0.97, 3)
    ax_a, ax_b = fig.axes
    assert ax_a.get_xscale() == "log" and len(ax_a.patches) == 2 * 39  # two histograms
    assert ax_b.get_ylabel() == "R² of 3-year campaigns [-]"


# --- the target of a fit of synthetic data (closed_form_target) -----------------------------

#: A site whose truncation shift is large (S02 of the 3-site network of seed 0).
SITE_DESIGN = dataclasses.replace(DESIGN, alpha=1.107, beta=-1.3107, axle_passes_per_day=1400.0)


def test_closed_form_target_is_the_limit_of_a_long_record():
    """The quadrature agrees with a fit of a 40-year record's expected counts (the generator's
    own daily probabilities, friction scatter included, no binomial noise)."""
    days = synthetic.simulate_days(seed=7, n_days=40 * 365, design=SITE_DESIGN)
    expected = days[["n_passes", "rh_percent"]].assign(n_squeal=days["n_passes"]
                                                       * days["p_squeal"])
    long = fitting.fit_squeal_model(expected, KAPPA, method="mle")
    alpha, beta = recovery.closed_form_target(SITE_DESIGN, 40 * 365)
    assert alpha == pytest.approx(long.alpha, abs=0.015)
    assert beta == pytest.approx(long.beta, abs=0.03)
    # and both are far from the generating values: the bias is real
    assert beta < SITE_DESIGN.beta - 0.1 and alpha > SITE_DESIGN.alpha + 0.04


def test_the_target_moves_because_the_speed_law_is_truncated(monkeypatch):
    """Turning each mechanism off: without friction scatter the target barely moves; with
    the closed form's own (normal) speed law in the generator, it is the generating value."""
    n_days = 1096
    full = recovery.closed_form_target(SITE_DESIGN, n_days)
    still = dataclasses.replace(SITE_DESIGN, **{f: 0.0 for f in recovery.SCATTER_FIELDS})
    no_scatter = recovery.closed_form_target(still, n_days)
    assert abs(no_scatter[1] - full[1]) < 0.005 and abs(no_scatter[0] - full[0]) < 0.005
    assert full[1] - SITE_DESIGN.beta < -0.1

    def normal_law(mu, design=DESIGN):
        kappa = models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh)
        return models.squeal_probability_complex(mu, design.alpha, design.beta, kappa)

    monkeypatch.setattr(synthetic, "squeal_probability_per_pass", normal_law)
    for method in ("mle", "bins"):
        alpha, beta = recovery.closed_form_target(still, n_days, method=method)
        assert alpha == pytest.approx(SITE_DESIGN.alpha, abs=2e-4)
        assert beta == pytest.approx(SITE_DESIGN.beta, abs=5e-4)


@pytest.mark.parametrize("method", ["mle", "bins"])
def test_the_fit_is_unbiased_for_its_target_and_covers_it(method):
    """Over 60 two-year campaigns each method scatters about its target, not the generating
    value, and its month-jackknife intervals cover the target in most campaigns."""
    n_days = 730
    runs = recovery.parameter_recovery(
        lambda s: synthetic.simulate_days(s, n_days, design=SITE_DESIGN), 60, KAPPA,
        seed=300, methods=(method,))
    alpha_t, beta_t = recovery.closed_form_target(SITE_DESIGN, n_days, method)
    on_target = recovery.recovery_summary(runs, alpha_t, beta_t).to_frame().loc[method]
    on_design = recovery.recovery_summary(runs, SITE_DESIGN.alpha,
                                          SITE_DESIGN.beta).to_frame().loc[method]
    assert abs(on_target["beta_bias"]) < 0.05 < abs(on_design["beta_bias"])
    assert on_target["beta_coverage"] >= 0.8 and on_target["alpha_coverage"] >= 0.8
    assert on_design["beta_coverage"] < on_target["beta_coverage"]


def test_closed_form_targets_records_both_methods():
    t = recovery.closed_form_targets(SITE_DESIGN, 365)
    assert set(t) >= {"mle", "bins", "definition", "mu_intercept", "mu_slope_per_rh_percent"}
    assert t["bins"]["bin_width_percent"] == 10.0
    assert abs(t["bins"]["beta"] - t["mle"]["beta"]) < 0.05
    with pytest.raises(recovery.SquealError):
        recovery.closed_form_target(SITE_DESIGN, 365, method="nope")


def test_a_week_has_no_bins_target_but_an_mle_one():
    t = recovery.closed_form_targets(SITE_DESIGN, 7)
    assert t["bins"] is None and t["mle"]["beta"] < SITE_DESIGN.beta


def test_pooled_target_of_one_site_is_its_target_and_of_equal_sites_their_beta(monkeypatch):
    beta, alphas = recovery.pooled_closed_form_target({"A": SITE_DESIGN}, {"A": 730})
    alpha_1, beta_1 = recovery.closed_form_target(SITE_DESIGN, 730)
    assert beta == pytest.approx(beta_1, abs=1e-9) and alphas["A"] == pytest.approx(alpha_1)

    def normal_law(mu, design=DESIGN):
        kappa = models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh)
        return models.squeal_probability_complex(mu, design.alpha, design.beta, kappa)

    monkeypatch.setattr(synthetic, "squeal_probability_per_pass", normal_law)
    still = recovery.scaled_scatter_design(SITE_DESIGN, 0.0)
    other = dataclasses.replace(still, alpha=1.3, axle_passes_per_day=900.0,
                                tz="Australia/Perth")
    beta, alphas = recovery.pooled_closed_form_target({"A": still, "B": other},
                                                      {"A": 730, "B": 400})
    assert beta == pytest.approx(still.beta, abs=5e-4)
    assert alphas["B"] == pytest.approx(1.3, abs=2e-4)


def test_expected_daily_probability_is_computed_once_and_read_only():
    """recovery.expected_daily_probability keeps its nodes per (design, days, nodes): a second
    call hands out the same read-only arrays, equal to a fresh computation; another design
    gets its own."""
    design = synthetic.CampaignDesign()
    first = recovery.expected_daily_probability(design, 400)
    again = recovery.expected_daily_probability(design, 400)
    fresh = recovery._expected_daily_probability.__wrapped__(
        design, 400, recovery.QUADRATURE_NODES, synthetic.squeal_probability_per_pass)
    for a, b, c in zip(first, again, fresh, strict=True):
        assert a is b and not a.flags.writeable
        np.testing.assert_array_equal(a, c)
    with pytest.raises(ValueError):
        first[2][0] = 0.0
    other = recovery.expected_daily_probability(
        recovery.scaled_scatter_design(design, 2.0), 400)
    assert not np.array_equal(other[2], first[2])


def test_normal_speed_law_option_turns_the_truncation_off():
    """The keyword does what the monkeypatched test above does: without friction scatter the
    target is the generating value; with it, only the scatter's slight flattening remains."""
    n_days = 1096
    normal = recovery.normal_speed_law_probability
    still = dataclasses.replace(SITE_DESIGN, **{f: 0.0 for f in recovery.SCATTER_FIELDS})
    alpha, beta = recovery.closed_form_target(still, n_days, probability_per_pass=normal)
    assert (alpha, beta) == (pytest.approx(SITE_DESIGN.alpha, abs=1e-9),
                             pytest.approx(SITE_DESIGN.beta, abs=1e-9))
    _, beta_scatter = recovery.closed_form_target(SITE_DESIGN, n_days,
                                                  probability_per_pass=normal)
    assert 0 < abs(beta_scatter - SITE_DESIGN.beta) < 0.005
    # the default is still the generator's truncated law (and its cache is not mixed up)
    assert recovery.closed_form_target(still, n_days)[1] < SITE_DESIGN.beta - 0.1
    designs = {"A": still, "B": dataclasses.replace(still, beta=-1.0, alpha=1.0)}
    pooled, _ = recovery.pooled_closed_form_target(designs, {"A": n_days, "B": n_days},
                                                   probability_per_pass=normal)
    assert -1.0 > pooled > SITE_DESIGN.beta  # between the two generating betas


def test_residual_persistence_is_the_contaminations():
    on = recovery.residual_persistence(SITE_DESIGN, 1096, 3)
    off = recovery.residual_persistence(dataclasses.replace(SITE_DESIGN, contamination_sd=0.0),
                                        1096, 3)
    assert on["lag_one"] > 0.1 > 0.05 > off["lag_one"]
    assert off["month_share"] > 0.98 > 0.9 > on["month_share"]
