"""The intervals of alpha, beta: blocks chosen from the data, joint region, coverage study."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from squeal import models
from squeal.errors import SquealError
from squeal.stats import fitting, jackknife, significance
from squeal.studies import coverage, network, recovery, synthetic


def _persistent_series(n, c, phi, seed):
    """c of the variance an AR(1) of lag-one autocorrelation phi, 1 - c white noise."""
    rng = np.random.default_rng(seed)
    ar = synthetic.ar1_series(rng, n, phi, math.sqrt(c))
    return ar + rng.normal(0.0, math.sqrt(1.0 - c), n)


def test_residual_autocorrelation_of_an_ar1_series():
    x = synthetic.ar1_series(np.random.default_rng(1), 20_000, 0.6, 1.0)
    acf = jackknife.residual_autocorrelation(np.arange(x.size), x, 3)
    assert acf == pytest.approx([0.6, 0.36, 0.216], abs=0.03)


def test_residual_autocorrelation_skips_pairs_across_a_gap():
    # days 0-2 and 10-12: no pair is 5 days apart, so lag 5 is undefined
    offsets = np.array([0, 1, 2, 10, 11, 12])
    acf = jackknife.residual_autocorrelation(offsets, np.array([1.0, 2, 3, 1, 2, 3]), 9)
    assert math.isnan(acf[4]) and np.isfinite(acf[0]) and np.isfinite(acf[7])


def test_persistence_recovers_a_persistent_part_plus_noise():
    x = _persistent_series(50_000, 0.3, 0.85, 2)
    c, phi = jackknife.persistence(
        jackknife.residual_autocorrelation(np.arange(x.size), x, 60))
    assert c == pytest.approx(0.3, abs=0.04) and phi == pytest.approx(0.85, abs=0.03)


@pytest.mark.parametrize("b", [1, 7, 30, 91])
def test_block_variance_share_is_the_bartlett_sum(b):
    c, phi = 0.15, 0.9
    lags = np.arange(1, 20_000)
    rho = c * phi**lags
    direct = (1 + 2 * np.sum((1 - lags[: b - 1] / b) * rho[: b - 1])) / (1 + 2 * rho.sum())
    assert jackknife.block_variance_share(b, c, phi) == pytest.approx(direct, rel=1e-9)


def test_block_variance_share_matches_simulated_block_sums():
    # the variance of block means of b days, times b, against the long-run variance
    c, phi, b = 0.4, 0.9, 30
    x = _persistent_series(600_000, c, phi, 3)
    block_var = b * x[: x.size // b * b].reshape(-1, b).mean(1).var()
    long_run = 1 + 2 * c * phi / (1 - phi)
    assert block_var / long_run == pytest.approx(jackknife.block_variance_share(b, c, phi),
                                                 abs=0.03)


def test_the_last_block_is_reported_with_its_true_length():
    """1095 days in blocks of 136 are 8 blocks of 136 days and a ninth of 7, and are reported
    so; when the blocks divide the span, no last block is singled out."""
    sizes = np.bincount(jackknife.block_index(np.arange(1095), 136))
    assert list(sizes) == [136] * 8 + [7]
    ragged = jackknife.BlockChoice(136, 0.3, 0.9, 0.95, span_days=1095)
    assert ragged.last_block_days == jackknife.last_block_days(1095, 136) == 7
    assert jackknife.describe(9, 36, ragged) == (
        "delete-one-block jackknife over 9 blocks of 136 days, the last of 7 "
        "(chosen from the residuals' persistence)")
    even = jackknife.BlockChoice(136, 0.3, 0.9, 0.95, span_days=1088)
    assert even.last_block_days == 136
    assert "the last" not in jackknife.describe(8, 36, even)
    assert [jackknife.last_block_days(n, 10) for n in (1, 9, 10, 11, 20, 21)] == [
        1, 9, 10, 1, 10, 1]


def test_choose_block_days_persistent_capped_and_loose():
    days = np.arange(1095)
    persistent = jackknife.choose_block_days(days, _persistent_series(1095, 0.3, 0.9, 5))
    assert persistent.block_days == 1095 // jackknife.MIN_BLOCKS  # the cap binds
    assert persistent.variance_share < jackknife.BLOCK_VARIANCE_SHARE
    loose = jackknife.choose_block_days(days, _persistent_series(1095, 0.3, 0.9, 5), share=0.7)
    assert 1 < loose.block_days < persistent.block_days
    assert loose.variance_share >= 0.7
    short = jackknife.choose_block_days(days, _persistent_series(1095, 0.3, 0.3, 6))
    assert short.block_days < loose.block_days  # weaker persistence: shorter blocks


def test_block_jackknife_of_independent_days_is_valid_if_wide():
    # white noise may be read as a faint long persistence: longer blocks, never shorter ones
    rng = np.random.default_rng(4)
    choices = [jackknife.choose_block_days(np.arange(1095), rng.normal(size=1095))
               for _ in range(20)]
    assert all(1 <= c.block_days <= 1095 // jackknife.MIN_BLOCKS for c in choices)
    assert max(c.c * c.phi for c in choices) < 0.1  # any persistence read into noise is faint


@pytest.fixture(scope="module")
def s01_days():
    _, seed, design = network.network_sites(3, 0)[0]
    days = synthetic.simulate_days(seed, 1095, design)
    return days, float(models.speed_ratio_kappa(design.mean_speed_kmh, design.sd_speed_kmh))


@pytest.mark.parametrize("method", fitting.METHODS)
def test_block_interval_groups_and_quantiles(s01_days, method):
    days, kappa = s01_days
    fit = fitting.fit_squeal_model(days, kappa, method=method, interval="block")
    month = fitting.fit_squeal_model(days, kappa, method=method, interval="month")
    assert (fit.alpha, fit.beta) == (month.alpha, month.beta)  # same estimate, other interval
    assert fit.interval == "block" and month.interval == "month"
    assert fit.n_blocks == math.ceil(1095 / fit.block_days)
    assert 31 < fit.block_days <= 1095 // jackknife.MIN_BLOCKS
    # the blocks are cut from the first calendar day: the last holds what is left of the span
    offsets = jackknife.day_offsets(days)
    span = int(offsets.max()) + 1
    assert fit.last_block_days == span - (fit.n_blocks - 1) * fit.block_days < fit.block_days
    last = jackknife.block_index(offsets, fit.block_days) == fit.n_blocks - 1
    assert offsets[last].min() >= span - fit.last_block_days
    assert jackknife.blocks_phrase(fit.n_blocks, fit.block_days, fit.last_block_days) in (
        fit.se_method)
    assert fit.as_dict()["last_block_days"] == fit.last_block_days
    assert month.n_blocks == 36 and month.block_days == 0
    t = stats.t.ppf(0.975, fit.n_blocks - 1)
    assert fit.beta_ci[1] - fit.beta == pytest.approx(t * fit.beta_se)
    nu = fit.n_blocks - 1
    region = fit.joint_region
    assert region.quantile == pytest.approx(stats.t.ppf(0.5 + math.sqrt(0.95) / 2, nu))
    assert region.ellipse_quantile == pytest.approx(
        2 * nu / (nu - 1) * stats.f.ppf(0.95, 2, nu - 1))
    assert significance.slope_test(fit)["df"] == nu


def test_joint_region_contains_the_estimate_not_a_far_point(s01_days):
    days, kappa = s01_days
    fit = fitting.fit_squeal_model(days, kappa, method="mle", interval="block")
    region = fit.joint_region
    assert fit.mu_bar == pytest.approx(np.mean(models.friction_from_humidity(
        days["rh_percent"], fit.mu_intercept, fit.mu_slope_per_rh_percent)))
    # lambda = alpha + beta mu_bar is nearly uncorrelated with beta, unlike alpha (~ -1)
    c = fit.covariance
    cov_lb = c[0, 1] + fit.mu_bar * c[1, 1]
    assert abs(cov_lb / (region.level_se * fit.beta_se)) < 0.5 < abs(fit.corr_alpha_beta)
    assert fit.joint_covers(fit.alpha, fit.beta) is True
    # a point inside both marginal intervals but off the alpha-beta ridge (corr ~ -1)
    off_ridge = (fit.alpha + 0.8 * (fit.alpha_ci[1] - fit.alpha),
                 fit.beta + 0.8 * (fit.beta_ci[1] - fit.beta))
    assert fit.alpha_ci[0] < off_ridge[0] < fit.alpha_ci[1]
    assert fit.joint_covers(*off_ridge) is False
    assert region.ellipse_covers(*off_ridge) is False
    # along the ridge (lambda fixed) out to 0.9 q se(beta): inside; to 1.1 q se(beta): outside
    for share, inside in ((0.9, True), (1.1, False)):
        b = fit.beta + share * region.quantile * fit.beta_se
        assert fit.joint_covers(region.level - b * fit.mu_bar, b) is inside
    corners = region.corners()
    assert len(corners) == 4
    centre = np.mean(corners, axis=0)
    assert centre == pytest.approx([fit.alpha, fit.beta])
    for a, b in corners:  # each corner lies on the region's edge: just inside, not beyond
        assert fit.joint_covers(centre[0] + 0.999 * (a - centre[0]),
                                centre[1] + 0.999 * (b - centre[1])) is True
        assert fit.joint_covers(centre[0] + 1.01 * (a - centre[0]),
                                centre[1] + 1.01 * (b - centre[1])) is False
    days_fit = fitting.fit_squeal_model(days, kappa, method="mle", interval="days")
    assert days_fit.n_blocks == 0 and math.isnan(days_fit.interval_df)
    assert days_fit.joint_region.quantile == pytest.approx(
        stats.norm.ppf(0.5 + math.sqrt(0.95) / 2))
    assert days_fit.joint_region.ellipse_quantile == pytest.approx(stats.chi2.ppf(0.95, 2))


def test_unknown_interval_is_refused(s01_days):
    days, kappa = s01_days
    with pytest.raises(SquealError, match="unknown interval"):
        fitting.fit_squeal_model(days, kappa, interval="bootstrap")


def test_interval_study_and_coverage_table():
    designs = coverage.site_designs(3, 0, 1.0)
    assert list(designs) == ["S01", "S02", "S03"]
    design, n_days = designs["S02"]
    assert n_days == 365 and design.tz == "Australia/Brisbane"
    study = coverage.interval_study(design, n_days, 4, seed=7, methods=("mle",))
    assert len(study) == 4 * len(fitting.INTERVALS)
    inside = (study["alpha_lo"] <= study["target_alpha"]) & (
        study["target_alpha"] <= study["alpha_hi"])
    assert (inside == study["alpha_covers"]).all()
    table = coverage.coverage_table(study)
    row = table.loc[("mle", "days")]
    p = study.loc[study["interval"] == "days", "beta_covers"].mean()
    assert row["beta_coverage"] == p
    assert row["beta_coverage_mc_se"] == pytest.approx(math.sqrt(p * (1 - p) / 4))
    assert row["beta_sd"] == pytest.approx(
        study.loc[study["interval"] == "days", "beta"].std())
    # wider intervals of the same estimates cover at least as often
    assert (table.loc[("mle", "month"), "beta_se_median"]
            > table.loc[("mle", "days"), "beta_se_median"])
    pooled = coverage.pooled_coverage(table.assign(site="S02").set_index("site", append=True))
    assert pooled.loc[("mle", "days"), "n_campaigns"] == 4


def test_cli_interval_choices_are_the_fits():
    from squeal.cli import options

    assert options.INTERVALS == fitting.INTERVALS
    assert options.DEFAULT_INTERVAL == fitting.DEFAULT_INTERVAL


def test_committed_study_supports_the_default_interval():
    """What the docs say of benchmarks/results/coverage.csv: over three-year campaigns the
    default block jackknife covers within 3 Monte Carlo standard errors of 95 %, the month
    jackknife short of that, and the joint region beats Hotelling's ellipse."""
    table = coverage.results_table(coverage.load_results(), 3.0)
    for m in fitting.METHODS:
        block, month = table.loc[(m, fitting.DEFAULT_INTERVAL)], table.loc[(m, "month")]
        for what in ("α", "β", "joint region"):
            assert abs(block[f"{what} [%]"] - 95.0) < 3 * block[f"{what} ± [%]"]
        assert month["β [%]"] < 95.0 - 3 * month["β ± [%]"]
        assert block["ellipse [%]"] < block["joint region [%]"]


def test_committed_study_with_one_speed_per_train_supports_the_default_interval():
    """Campaigns with one speed per train (benchmarks/results/coverage.csv, its rows of
    ``speed_per`` train): the default block jackknife still covers alpha, beta and the joint
    region within 3 Monte Carlo standard errors of 95 %, for both fits."""
    table = coverage.results_table(coverage.load_results(speed_per="train"), 3.0)
    for m in fitting.METHODS:
        block = table.loc[(m, fitting.DEFAULT_INTERVAL)]
        for what in ("α", "β", "joint region"):
            assert abs(block[f"{what} [%]"] - 95.0) < 3 * block[f"{what} ± [%]"], (m, what)


@pytest.fixture(scope="module")
def small_network():
    from squeal.studies import network

    sim = network.simulate_network_days(n_sites=3, seed=0, years=1)
    designs = {s: d for s, _, d in network.network_sites(3, 0)}
    kappa = {s: float(models.speed_ratio_kappa(d.mean_speed_kmh, d.sd_speed_kmh))
             for s, d in designs.items()}
    return {s: v["days"] for s, v in sim.items()}, kappa


def test_pooled_interval_kinds(small_network):
    from squeal.stats import pooled

    frames, kappa = small_network
    fits = {iv: pooled.fit_pooled(frames, kappa, interval=iv) for iv in pooled.INTERVALS}
    assert pooled.fit_pooled(frames, kappa).interval == pooled.INTERVALS[0] == "block"
    assert len({f.beta for f in fits.values()}) == 1  # one estimate, three intervals
    month, block, days = fits["month"], fits["block"], fits["days"]
    assert (month.interval, month.n_blocks, month.block_days) == ("month", 12, 0)
    assert month.interval_df == 11 and month.n_months == 12
    assert days.interval == "days" and days.n_blocks == 0 and math.isnan(days.interval_df)
    # the block: choose_block_days on each calendar day's sum of the sites' Pearson residuals
    parts = []
    for s in block.sites:
        d = frames[s].loc[frames[s]["n_passes"] > 0]
        mu = models.friction_from_humidity(d["rh_percent"], block.mu_intercept,
                                           block.mu_slope_per_rh_percent)
        p = stats.norm.cdf(math.sqrt(2) * (block.alpha[s] + block.beta * mu - kappa[s]))
        parts.append(pd.DataFrame({"date": pd.to_datetime(d["date"]), "r": (
            jackknife.pearson_residuals(d["n_passes"], d["n_squeal"], p))}))
    per_day = pd.concat(parts).groupby("date")["r"].sum()
    offsets = ((per_day.index - per_day.index.min()) // pd.Timedelta(days=1)).to_numpy()
    choice = jackknife.choose_block_days(offsets, per_day.to_numpy())
    assert block.block_days == choice.block_days > 1
    assert block.n_blocks == len(np.unique(offsets // choice.block_days))
    assert block.interval_df == block.n_blocks - 1
    assert f"{block.n_blocks} blocks of {block.block_days} days" in block.se_method
    assert block.last_block_days == int(offsets.max()) + 1 - (
        int(offsets.max()) // choice.block_days * choice.block_days)
    assert jackknife.blocks_phrase(block.n_blocks, block.block_days, block.last_block_days) in (
        block.se_method)
    q = stats.t.ppf(0.975, block.n_blocks - 1)
    se = math.sqrt(block.covariance[-1, -1])
    assert block.beta_ci == pytest.approx((block.beta - q * se, block.beta + q * se))
    d = block.as_dict()
    assert (d["interval"], d["n_blocks"], d["block_days"], d["last_block_days"],
            d["interval_df"]) == ("block", block.n_blocks, block.block_days,
                                  block.last_block_days, block.n_blocks - 1)
    with pytest.raises(SquealError, match="interval must be one of"):
        pooled.fit_pooled(frames, kappa, interval="bootstrap")


def test_pooled_interval_study_scores_against_the_pooled_target():
    from squeal.stats import pooled
    from squeal.studies import network

    study = coverage.pooled_interval_study(3, years=1.0, seed=5)
    assert len(study) == 3 * len(pooled.INTERVALS)
    designs = {s: d for s, _, d in network.network_sites(3, 0)}
    target, _ = recovery.pooled_closed_form_target(designs, {s: 365 for s in designs})
    assert (study["target_beta"] == target).all()
    inside = (study["beta_lo"] <= target) & (target <= study["beta_hi"])
    assert (inside == study["beta_covers"]).all()
    table = coverage.pooled_coverage_table(study)
    p = study.loc[study["interval"] == "block", "beta_covers"].mean()
    assert table.loc["block", "beta_coverage"] == p
    assert table.loc["block", "beta_coverage_mc_se"] == pytest.approx(
        math.sqrt(p * (1 - p) / 3))
    assert table.loc["month", "groups_median"] == 12
    assert table.loc["block", "beta_se_median"] > table.loc["days", "beta_se_median"]


def test_committed_pooled_study_supports_the_default_interval():
    """What the docs say of benchmarks/results/coverage_pooled.csv: the pooled fit's default
    block jackknife covers the pooled beta's target within 3 Monte Carlo standard errors of
    95 %, the month jackknife and independent days less."""
    from squeal.stats import pooled

    table = coverage.load_pooled_results()
    assert list(table.index) == list(pooled.INTERVALS)
    block, month, days = (table.loc[k] for k in ("block", "month", "days"))
    assert abs(block["beta_coverage"] - 0.95) < 3 * block["beta_coverage_mc_se"]
    assert days["beta_coverage"] < month["beta_coverage"] < block["beta_coverage"]
    assert (table["n_sites"] == 3).all() and (table["years"] == 3.0).all()


# --- what the network chapter's arguments rest on ---------------------------------------------

def test_line_correlation_is_the_least_squares_correlation():
    from squeal.stats import intervals

    mu = np.random.default_rng(2).uniform(0.39, 0.55, 400)
    x = np.column_stack([np.ones_like(mu), mu])
    cov = np.linalg.inv(x.T @ x)
    expected = cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1])
    assert intervals.line_correlation(mu) == pytest.approx(expected, rel=1e-12)
    # centred points: uncorrelated; points far from zero: nearly collinear
    assert abs(intervals.line_correlation(mu - mu.mean())) < 1e-12
    assert intervals.line_correlation(mu) < -0.99


def test_block_calibration_follows_the_variance_share():
    # no persistence: the t interval is exact and the median SE is chi's median
    share, ratio, cover = jackknife.block_calibration(30, 36, 0.0, 0.9)
    assert share == 1.0 and cover == pytest.approx(jackknife.CONFIDENCE, abs=1e-12)
    assert ratio == pytest.approx(math.sqrt(stats.chi2.median(35) / 35))
    # persistence: months keep less of the variance and cover less; longer blocks more
    short = jackknife.block_calibration(30, 36, 0.2, 0.885)
    long = jackknife.block_calibration(130, 9, 0.2, 0.885)
    assert short[0] < long[0] < 1 and short[2] < long[2] < jackknife.CONFIDENCE
    # the coverage is the t law's at the shrunk quantile
    q = stats.t.ppf(0.5 + jackknife.CONFIDENCE / 2, 35)
    assert short[2] == pytest.approx(2 * stats.t.cdf(q * math.sqrt(short[0]), 35) - 1)


def test_calibration_table_scores_the_committed_study():
    table = coverage.calibration_table(coverage.load_results(), 3.0)
    assert set(table.index.unique("interval")) == {
        "block", "month", "fixed30", "fixed61", "fixed91", "fixed182"}
    results = coverage.load_results().xs(3.0, level="years")
    s01 = results.loc[("S01", "mle", "block")]
    one = jackknife.block_calibration(30, results.loc[("S01", "mle", "month"), "groups_median"],
                                      s01["persistence_c_median"], s01["persistence_phi_median"])
    # the month row is the mean over sites of each site's prediction; S01's is one of them
    per_site = [jackknife.block_calibration(
        30, results.loc[(s, "mle", "month"), "groups_median"],
        results.loc[(s, "mle", "block"), "persistence_c_median"],
        results.loc[(s, "mle", "block"), "persistence_phi_median"])[2]
        for s in results.index.unique("site")]
    assert float(one[2]) in [float(v) for v in per_site]
    assert table.loc[("mle", "month"), "coverage_predicted"] == pytest.approx(np.mean(per_site))
    assert (table["coverage_predicted"] < jackknife.CONFIDENCE).all()
