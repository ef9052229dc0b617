"""squeal.studies.joint_scatter: the estimated correlation of (lambda, beta) against Wishart's
law."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from squeal.stats import fitting
from squeal.studies import coverage, joint_scatter, synthetic


def test_wishart_correlations_follow_the_sample_correlation_law():
    r = joint_scatter.wishart_correlations(np.full(4000, 8), 0.5, seed=3)
    # the sample correlation of nu + 1 normal pairs: centred a little below rho, sd about
    # (1 - rho^2) / sqrt(nu)
    assert abs(np.median(r) - 0.5) < 0.03
    assert r.std() == pytest.approx((1 - 0.25) / np.sqrt(8), rel=0.15)
    assert (joint_scatter.wishart_correlations([8, 9], 0.2, seed=1)
            == joint_scatter.wishart_correlations([8, 9], 0.2, seed=1)).all()


def test_summary_finds_no_excess_in_wishart_data_and_finds_one_in_wider_data():
    """The rule can fail both ways: r_hat drawn from Wishart's own law matches its sd; r_hat
    drawn wider does not."""
    rng = np.random.default_rng(0)
    n = 3000
    level = rng.standard_normal(n)
    beta = rng.standard_normal(n)  # independent: rho ~ 0
    df = np.full(n, 8)
    wishart = pd.DataFrame({"level": level, "beta": beta, "df": df,
                            "r_hat": joint_scatter.wishart_correlations(df, 0.0, seed=9)})
    s = joint_scatter.scatter_summary(wishart)
    assert abs(s["rho"]) < 0.05 and s["r_hat_sd"] == pytest.approx(s["wishart_sd"], rel=0.06)
    wider = wishart.assign(r_hat=np.clip(1.5 * wishart["r_hat"], -1, 1))
    assert joint_scatter.scatter_summary(wider)["r_hat_sd"] > 1.3 * s["wishart_sd"]


def test_correlation_scatter_rows_are_the_fits():
    design, n_days = coverage.site_designs(3, 0, 3.0)["S01"]
    study = joint_scatter.correlation_scatter(design, n_days, 2, seed=5)
    kappa = 37.2 / (14.3 * np.sqrt(2))
    fit = fitting.fit_squeal_model(synthetic.simulate_days(5, n_days, design=design),
                                   float(kappa), method="mle")
    row = study.set_index("seed").loc[5]
    assert row["beta"] == pytest.approx(fit.beta, rel=1e-6)
    assert row["df"] == fit.interval_df and -1 <= row["r_hat"] <= 1


def test_committed_results_cover_both_methods_and_every_design():
    table = joint_scatter.load_results()
    assert set(table.index.unique("method")) == set(fitting.METHODS)
    assert set(table.index.unique("site")) == set(coverage.site_designs(3, 0, 3.0))
    assert (table["n_campaigns"] >= 300).all()
