"""The chapter "A network of curves: per-site fits, coverage and the pooled β", as the book
executes it; its glued numbers are checked against the library run independently on the same
synthetic network and against the committed coverage studies."""

from __future__ import annotations

import math

import numpy as np
import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal import models
from squeal.paper import paper_value
from squeal.stats import fitting, intervals, jackknife, pooled
from squeal.studies import coverage, recovery, synthetic
from squeal.studies import network as synthetic_network

BOOK = chapter_parameters("network-statistics")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("network-statistics")


@pytest.mark.chapter
def test_fits_are_the_library_fits_of_the_same_network(glued):
    sim = synthetic_network.simulate_network_days(
        n_sites=BOOK["n_sites"], seed=BOOK["network_seed"], years=BOOK["fit_years"])
    kappa = {s: v["truth"]["kappa"] for s, v in sim.items()}
    fits = {s: fitting.fit_squeal_model(v["days"], kappa[s], method="mle")
            for s, v in sim.items()}
    inside = sum(f.beta_ci[0] < sim[s]["truth"]["beta"] < f.beta_ci[1] for s, f in fits.items())
    assert glued["beta_inside"] == inside
    designs = {s: d for s, _, d in synthetic_network.network_sites(BOOK["n_sites"],
                                                                    BOOK["network_seed"])}
    targets = {s: recovery.closed_form_target(designs[s], len(v["days"]), "mle")
               for s, v in sim.items()}
    n_days_of = {s: len(v["days"]) for s, v in sim.items()}
    on_target = sum(f.beta_ci[0] < targets[s][1] < f.beta_ci[1] for s, f in fits.items())
    assert glued["beta_target_inside"] == on_target
    shifts = [targets[s][1] - designs[s].beta for s in sim]
    assert math.isclose(glued["beta_shift_min"], min(shifts), abs_tol=1e-5)
    assert glued["beta_shift_max"] < 0  # the truncated speed law steepens the closed form
    assert 0 <= glued["scatter_effect"] < 0.01
    widths = [f.beta_ci[1] - f.beta_ci[0] for f in fits.values()]
    se = np.array([math.sqrt(f.covariance[1, 1]) for f in fits.values()])
    assert math.isclose(glued["site_beta_se_median"], float(np.median(se)), rel_tol=1e-9)
    assert math.isclose(glued["combined_se_ratio"],
                        float(np.median(se)) / (1 / math.sqrt(np.sum(1 / se**2))), rel_tol=1e-9)
    assert math.isclose(glued["beta_truth_sd"], float(np.std(
        [v["truth"]["beta"] for v in sim.values()], ddof=1)), rel_tol=1e-9)
    assert math.isclose(glued["site_beta_width_median"], float(np.median(widths)), rel_tol=1e-9)
    pool = pooled.fit_pooled({s: v["days"] for s, v in sim.items()}, kappa)
    assert math.isclose(glued["beta_pooled"], pool.beta, rel_tol=1e-9)
    assert math.isclose(glued["beta_pooled_width"], pool.beta_ci_width, rel_tol=1e-9)
    assert math.isclose(glued["width_ratio"], np.median(widths) / pool.beta_ci_width,
                        rel_tol=1e-9)
    assert pool.n_months == glued["pooled_n_months"] == 12 * BOOK["fit_years"]
    assert (pool.interval, pool.n_blocks, pool.block_days) == (
        "block", glued["pooled_n_blocks"], glued["pooled_block_days"])
    assert glued["pooled_blocks_phrase"] == jackknife.blocks_phrase(
        pool.n_blocks, pool.block_days, pool.last_block_days)
    assert glued["pooled_blocks_phrase"].startswith(
        f"{pool.n_blocks} blocks of {pool.block_days} days")
    month = pooled.fit_pooled({s: v["days"] for s, v in sim.items()}, kappa, interval="month")
    assert math.isclose(glued["beta_pooled_month_width"], month.beta_ci_width, rel_tol=1e-9)
    cov_pooled = coverage.load_pooled_results()
    for kind in pooled.INTERVALS:
        assert glued[f"cov_pooled_{kind}"] == 100 * cov_pooled.loc[kind, "beta_coverage"]
    assert glued["cov_pooled_years"] == cov_pooled.loc["block", "years"]
    assert glued["cov_pooled_sites"] == cov_pooled.loc["block", "n_sites"] == 3
    # what the prose says: blocks cover at 95 % within Monte Carlo error, months and days less
    assert abs(glued["cov_pooled_block"] - 95.0) < 3 * glued["cov_pooled_mc_se"]
    assert glued["cov_pooled_days"] < glued["cov_pooled_month"] < glued["cov_pooled_block"]
    assert -1 <= glued["corr_median"] <= 1
    common = synthetic_network.simulate_network_days(
        n_sites=BOOK["n_sites"], seed=BOOK["network_seed"], years=BOOK["fit_years"],
        network=synthetic_network.NetworkDesign(beta_rel_halfwidth=0.0))
    assert {v["truth"]["beta"] for v in common.values()} == {glued["beta_common_truth"]}
    pool_common = pooled.fit_pooled({s: v["days"] for s, v in common.items()}, kappa)
    assert math.isclose(glued["beta_common"], pool_common.beta, rel_tol=1e-9)
    inside = pool_common.beta_ci[0] < glued["beta_common_truth"] < pool_common.beta_ci[1]
    assert glued["common_contains_truth"] == ("contains" if inside else "does not contain")
    n_days = {s: len(v["days"]) for s, v in common.items()}
    common_designs = {s: d for s, _, d in synthetic_network.network_sites(
        BOOK["n_sites"], BOOK["network_seed"],
        synthetic_network.NetworkDesign(beta_rel_halfwidth=0.0))}
    target, _ = recovery.pooled_closed_form_target(common_designs, n_days, kappa)
    assert math.isclose(glued["beta_common_target"], target, rel_tol=1e-9)
    inside = pool_common.beta_ci[0] < target < pool_common.beta_ci[1]
    assert glued["common_contains_target"] == ("contains" if inside else "does not contain")
    assert target < glued["beta_common_truth"]
    betas = [v["truth"]["beta"] for v in sim.values()]
    assert glued["beta_truth_min"] == min(betas) and glued["beta_truth_max"] == max(betas)
    assert "Figure" in glued["fig_network_forest"]
    assert glued["forest_synthetic_marks"] == 4  # both panels say SYNTHETIC, twice each
    # the generator's mechanisms off in turn: the normal speed law gives back the generating
    # beta (exactly without friction scatter), so the target's shift is the truncation's
    normal = recovery.normal_speed_law_probability
    off = max(abs(recovery.closed_form_target(designs[s], len(v["days"]), "mle",
                                              probability_per_pass=normal)[1]
                  - designs[s].beta) for s, v in sim.items())
    assert math.isclose(glued["normal_law_effect"], off, rel_tol=1e-9)
    assert glued["normal_law_effect"] < 0.01 < -glued["beta_shift_max"]
    assert glued["normal_still_effect"] < 1e-9
    # the alpha-beta correlation is a straight line's at the days' friction
    mu = {s: models.friction_from_humidity(v["days"]["rh_percent"].to_numpy())
          for s, v in sim.items()}
    assert math.isclose(glued["corr_line_median"], float(np.median(
        [intervals.line_correlation(m) for m in mu.values()])), rel_tol=1e-12)
    assert abs(glued["corr_line_median"] - glued["corr_median"]) < 0.01
    assert glued["mu_days_lo"] == min(m.min() for m in mu.values())
    # the pooled target with the normal speed law is the sites' mean beta (nearly): the
    # unequal betas are not why the pooled interval misses that mean
    normal_target, _ = recovery.pooled_closed_form_target(designs, n_days_of, kappa,
                                                          probability_per_pass=normal)
    assert math.isclose(glued["beta_pooled_target_normal"], normal_target, rel_tol=1e-9)
    mean_truth = float(np.mean([designs[s].beta for s in sim]))
    assert math.isclose(glued["pooled_normal_from_mean"], normal_target - mean_truth,
                        rel_tol=1e-9)
    assert math.isclose(glued["pooled_truncation_shift"],
                        glued["beta_pooled_target"] - normal_target, rel_tol=1e-9)
    assert glued["pooled_truncation_shift"] < 0  # the truncation steepens beta, as per site
    # the levels and rules the prose states are the code's
    assert glued["ci_level"] == 100 * jackknife.CONFIDENCE == 100 * pool.confidence
    assert glued["curve_radius_paper"] == paper_value("curve_radius_m")
    assert glued["block_share_rule"] == 100 * jackknife.BLOCK_VARIANCE_SHARE
    assert glued["min_blocks"] == jackknife.MIN_BLOCKS
    assert glued["joint_level"] == math.sqrt(jackknife.CONFIDENCE)
    assert glued["contamination_ar1"] == synthetic.CampaignDesign().contamination_ar1


@pytest.mark.chapter
def test_coverage_numbers_are_the_committed_study(glued):
    from squeal.stats import jackknife
    from squeal.studies import coverage

    results = coverage.load_results()
    table = coverage.results_table(results, 3.0)
    for m in ("bins", "mle"):
        for kind in ("block", "month"):
            assert glued[f"cov_beta_{m}_{kind}"] == table.loc[(m, kind), "β [%]"]
            assert glued[f"cov_joint_{m}_{kind}"] == table.loc[(m, kind), "joint region [%]"]
        # what the prose says: months fall short, the default blocks do not
        assert glued[f"cov_beta_{m}_month"] < glued[f"cov_beta_{m}_block"]
        assert glued[f"cov_ellipse_{m}_block"] < glued[f"cov_joint_{m}_block"]
    assert glued["cov_campaigns"] == results.loc[(3.0, "S01", "bins", "block"), "n_campaigns"]
    assert math.isclose(glued["cov_share_month"], jackknife.block_variance_share(
        30, glued["cov_c"], glued["cov_phi"]), rel_tol=1e-12)
    assert glued["cov_share_month"] < 0.9 < glued["cov_share_block"]
    # what R(b) predicts, against the campaigns; the prose: it overstates the shortfall
    calibration = coverage.calibration_table(results, 3.0)
    for (m, kind), row in calibration.iterrows():
        assert glued[f"cal_{m}_{kind}_cov_pred"] == 100 * row["coverage_predicted"]
        assert glued[f"cal_{m}_{kind}_se"] == row["se_ratio"]
    one_year = coverage.calibration_table(results, 1.0).xs("block", level="interval")
    assert math.isclose(glued["cal_1y_share"], one_year["R"].mean(), rel_tol=1e-12)
    assert glued["cal_1y_share"] < jackknife.BLOCK_VARIANCE_SHARE  # "the cap binds"
    assert glued["cal_1y_cov_pred"] < 100 * jackknife.CONFIDENCE
    assert 0 < glued["cal_month_gap_lo"] <= glued["cal_month_gap_hi"] < 3
    assert glued["cal_bins_fixed30_cov_pred"] < glued["cal_bins_fixed91_cov_pred"]
    # the ellipse: the estimated correlation scatters more than Wishart's, by both methods
    from squeal.studies import joint_scatter

    scatter = joint_scatter.load_results()
    for m in ("bins", "mle"):
        rows = scatter.xs(m, level="method")
        assert math.isclose(glued[f"scatter_r_sd_{m}"], rows["r_hat_sd"].mean(), rel_tol=1e-12)
        assert (rows["r_hat_sd"] > rows["wishart_sd"] + 0.03).all()
    assert glued["scatter_rho_max"] < 0.2  # "nearly uncorrelated"
    # whose persistence: without the contamination it (nearly) vanishes
    assert glued["persist_lag_one_off"] < glued["persist_lag_one_on"] / 5
    assert glued["persist_month_share_off"] > 0.98 > glued["persist_month_share_on"]


@pytest.mark.chapter
def test_simultaneous_coverage_numbers_are_the_committed_rows(glued):
    """Simultaneous coverage over seeds: every glued number is the committed rows' summary, and
    what the prose says of them holds."""
    from squeal.studies import simultaneous_coverage

    sites, pooled_rows = simultaneous_coverage.load_results()
    check = simultaneous_coverage.simultaneous_coverage_summary(sites, pooled_rows)
    assert glued["ex_n_seeds"] == sites["seed"].nunique() == check.last_seed - check.first_seed + 1
    assert (glued["ex_first_seed"], glued["ex_ref_seed"]) == (0, 0)
    for m in fitting.METHODS:
        c = check.checks.loc[m]
        for key in ("pass_rate", "independent_rate", "joint_pass_rate", "pooled_beta_coverage"):
            assert glued[f"ex_{key}_{m}"] == 100 * c[key]
            assert glued[f"ex_{key}_se_{m}"] == 100 * c[f"{key}_se"]
        both = check.sites.loc[m, "both_coverage"]
        assert glued[f"ex_both_min_{m}"] == 100 * both.min()
        # a check of every site at once passes no more often than at its weakest site
        assert glued[f"ex_pass_rate_{m}"] <= glued[f"ex_both_min_{m}"]
        gap = c["pass_rate"] - c["independent_rate"]
        assert (glued[f"ex_indep_word_{m}"] == "within two standard errors of") == (
            abs(gap) <= 2 * c["pass_rate_se"])
        p = check.position.loc[m]
        assert glued[f"ex_ref_z_{m}"] == p["beta_z"]
        assert glued[f"ex_ref_se_above_{m}"] == 100 * (1 - p["beta_se_share_below"])
        assert (glued[f"ex_both_miss_{m}"], glued[f"ex_site_misses_{m}"]) == (
            c["n_both_miss"], c["n_site_misses"])
        assert glued[f"ex_both_miss_{m}"] > glued[f"ex_site_misses_{m}"] / 2  # "mostly"
        cov = check.sites.loc[m]
        within = all(((cov[f"{n}_coverage"] - jackknife.CONFIDENCE).abs()
                      <= 2 * cov[f"{n}_coverage_mc_se"]).all() for n in ("alpha", "beta"))
        assert glued[f"ex_each_within_{m}"] == ("all" if within else "not all")
    # the commands at the default seed 0: the bins fit misses at S01 only, as reported
    assert glued["ex_ref_result_bins"] == "fails" and glued["ex_ref_missed_bins"] == "S01"
    s01 = sites[(sites["seed"] == 0) & (sites["site"] == "S01") & (sites["method"] == "bins")]
    assert round(float(s01["alpha"].iloc[0]), 3) == 1.423
    assert round(float(s01["beta"].iloc[0]), 3) == -1.520
    assert glued["ex_ref_dev_bins"] < 0 and glued["ex_ref_share_bins"] < 50
    assert glued["ex_ref_se_above_bins"] > 50  # "narrow as well as off-centre"
    # the pooled fit is the probit MLE whatever --method: one pooled beta per seed
    by_method = pooled_rows.set_index(["method", "seed"])["beta"]
    assert (by_method.loc["bins"] == by_method.loc["mle"]).all()
    # the figure's dashed lines: |distance| > 1 exactly where squeal fit reported a miss
    distance = simultaneous_coverage.interval_distance(sites, "beta")
    assert ((distance.abs() <= 1) == sites["beta_covers"]).all()
    assert "Figure" in glued["fig_network_simultaneous"]
