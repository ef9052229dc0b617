"""The chapter "The field fit", as the book executes it; its glued numbers are
checked against the library run independently on the same synthetic campaign."""

from __future__ import annotations

import math
import tempfile

import numpy as np
import pytest
from chapter_runner import chapter_parameters, glued_figure_records, run_chapter

from squeal import models
from squeal.analysis import site
from squeal.paper import paper_value
from squeal.physics import probability
from squeal.stats import fitting, jackknife
from squeal.studies import campaign_files, synthetic

BOOK = chapter_parameters("field-fit")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("field-fit")


@pytest.fixture(scope="module")
def standin():
    campaign = synthetic.simulate_campaign(seed=BOOK["standin_seed"], years=BOOK["standin_years"],
                                           progress=False)
    with tempfile.TemporaryDirectory() as folder:
        files = campaign_files.write_campaign(campaign, folder, progress=False)
        analysis = site.analyse_site(files["passes"], files["weather"], tz=campaign.design.tz)
    return campaign, {m: analysis[m] for m in fitting.METHODS}


@pytest.mark.chapter
def test_standin_numbers_are_the_library_fit_of_the_same_campaign(glued, standin):
    campaign, fits = standin
    assert glued["n_passes_read"] == len(campaign.passes)
    assert glued["n_days"] == len(campaign.weather)
    assert glued["n_squeal"] == int(campaign.passes["squeal"].sum())
    assert math.isclose(glued["kappa"], models.speed_ratio_kappa(glued["mean_speed"],
                                                                 glued["sd_speed"]))
    for m, result in fits.items():
        f = result.fit
        assert math.isclose(glued[f"alpha_{m}"], f.alpha, rel_tol=1e-9)
        assert math.isclose(glued[f"beta_{m}"], f.beta, rel_tol=1e-9)
        assert math.isclose(glued[f"beta_{m}_lo"], f.beta_ci[0], rel_tol=1e-9)
        assert math.isclose(glued[f"r2_pearson_{m}"], f.r2_pearson, rel_tol=1e-9)
        assert math.isclose(glued[f"r2_det_{m}"], f.r2_determination, rel_tol=1e-9)
    assert glued["n_months"] == 12 * BOOK["standin_years"]
    # the blocks of the campaign's days as the prose names them, the last with its own length
    bins = fits["bins"].fit
    last = len(campaign.weather) - (bins.n_blocks - 1) * bins.block_days
    assert bins.last_block_days == last
    assert glued["blocks_phrase"] == f"{bins.n_blocks} blocks of {bins.block_days} days" + (
        f", the last of {last}" if last < bins.block_days else "")
    assert glued["dispersion_mle"] > 1.0  # the generator's friction scatter is overdispersion
    # a variance ratio; the prose also gives the sd ratio
    assert math.isclose(glued["dispersion_sd_ratio_mle"], math.sqrt(glued["dispersion_mle"]))
    inside = all(f.fit.alpha_ci[0] < 1.19 < f.fit.alpha_ci[1]
                 and f.fit.beta_ci[0] < -1.2 < f.fit.beta_ci[1] for f in fits.values())
    assert glued["containment"].startswith("Both") == inside


@pytest.mark.chapter
def test_the_chapter_keeps_the_key_numbers_the_intro_quotes(glued):
    from squeal.book import standin as standin_cache

    kept = standin_cache.standin_key_numbers(seed=BOOK["standin_seed"], years=BOOK["standin_years"])
    assert kept == {"passes_per_day": glued["passes_per_day"],
                    "mean_speed_kmh": glued["mean_speed"], "sd_speed_kmh": glued["sd_speed"],
                    "r2_bins": glued["r2_pearson_bins"]}


@pytest.mark.chapter
def test_paper_values_and_truncation_bias(glued):
    assert (glued["alpha_paper"], glued["beta_paper"], glued["r2_paper"]) == (1.19, -1.2, 0.87)
    for glued_name, name in (("curve_radius_paper", "curve_radius_m"),
                             ("passes_per_day_paper", "axle_passes_per_day"),
                             ("mean_speed_paper", "mean_speed_kmh"),
                             ("sd_speed_paper", "sd_speed_kmh"),
                             ("threshold_db_paper", "squeal_threshold_db")):
        assert glued[glued_name] == paper_value(name)
    assert (glued["alpha_truth"], glued["beta_truth"]) == (1.19, -1.2)  # generated with them
    assert math.isclose(glued["mu_dry"], 0.6) and math.isclose(glued["mu_wet"], 0.38)
    assert glued["n_bins"] == 10 and glued["standin_years"] == BOOK["standin_years"]
    assert math.isclose(glued["negative_speed_percent"],
                        100 * probability.negative_speed_fraction(37.2, 14.3))
    sd = glued["scatter_sd"]
    assert math.isclose(glued["attenuation"], 1 / math.sqrt(1 + 2 * 1.44 * sd**2))
    for m in fitting.METHODS:
        assert math.isclose(glued[f"alpha_trunc_bias_{m}"], glued[f"alpha_limit_{m}"] - 1.19)
        # the truncated speed law steepens the humidity trend: alpha up, beta down
        assert 0.0 < glued[f"alpha_trunc_bias_{m}"] < 0.1
        assert -0.2 < glued[f"beta_trunc_bias_{m}"] < 0.0


@pytest.mark.chapter
def test_recovery_and_r2_summaries_are_sane(glued):
    assert glued["n_recovery"] == BOOK["n_recovery"]
    for m in fitting.METHODS:
        for name in ("alpha", "beta"):
            for kind in ("cov_true", "cov_lim", "cov_lim_days"):
                assert 0.0 <= glued[f"{name}_{kind}_{m}"] <= 100.0
            assert glued[f"{name}_sd_{m}"] > 0.0
        assert glued[f"widening_{m}"] > 0.0
    for n in ("3y", "1y"):
        assert 0.0 < glued[f"r2_median_{n}"] <= 1.0
        assert 0 <= glued[f"r2_below_paper_{n}"] <= BOOK["n_recovery"]
    assert glued["r2_comparison"] in ("far higher than", "close to", "lower than")
    assert glued["simple_margin"] > 0.0  # eq (9) needs S_crit > c for the rising trend
    assert np.isfinite(glued["simple_r2"])
    for name in ("fig_friction_humidity", "fig_field_days", "fig_field_fit",
                 "fig_r2_distribution"):
        assert "Figure" in glued[name]


@pytest.mark.chapter
def test_figures_of_the_stand_in_are_marked_synthetic_inside_the_figure(glued):
    records = glued_figure_records("field-fit")
    for name in ("fig_field_days", "fig_field_fit", "fig_r2_distribution", "fig_r2_trains"):
        assert records[name]["synthetic"] is True, name
    assert records["fig_friction_humidity"]["synthetic"] is False  # eq (14), not stand-in data


@pytest.mark.chapter
def test_levels_are_the_fits_constant(glued):
    """The prose's interval level and the Monte Carlo error it quotes come from the code."""
    from squeal.studies import coverage

    assert glued["ci_level"] == 100 * jackknife.CONFIDENCE
    n = BOOK["n_recovery"]
    assert math.isclose(glued["coverage_mc_se"],
                        100 * math.sqrt(jackknife.CONFIDENCE * (1 - jackknife.CONFIDENCE) / n))
    table = coverage.results_table(coverage.load_results(), 3.0)
    assert glued["network_coverage_mc_se"] == table.xs("block", level=1)["β ± [%]"].max()


@pytest.mark.chapter
def test_r2_with_one_speed_per_train_is_the_library_study_of_the_same_seeds(glued):
    import dataclasses

    from squeal.studies import r2study

    design = synthetic.CampaignDesign()
    kappa = synthetic.truth_parameters(design)["kappa"]
    for mode in ("axle", "train"):
        r2 = r2study.r2_of_campaigns(dataclasses.replace(design, speed_per=mode),
                                     BOOK["n_recovery"], glued["n_days"], kappa,
                                     BOOK["recovery_seed"])
        assert math.isclose(glued[f"r2_median_{mode}"], float(np.median(r2)))
        assert math.isclose(glued[f"r2_at_least_paper_{mode}"],
                            100 * r2study.share_at_least(r2, 0.87))
    # the explanation: per train a day's fraction scatters far more about its probability
    assert glued["within_day_variance_ratio"] > 10.0
    assert glued["within_day_share_axle"] < glued["within_day_share_train"] <= 100.0
    assert glued["r2_tpd_value_first"] == BOOK["trains_per_day_levels"][0]
    assert glued["r2_tpd_value_last"] == BOOK["trains_per_day_levels"][-1]
    assert glued["tpd_direction"] == ("rises" if glued["r2_tpd_last"] > glued["r2_tpd_first"]
                                      else "falls")
    assert glued["within_direction"] == ("rises" if glued["r2_within_last"]
                                         > glued["r2_within_first"] else "falls")
    assert glued["scatter_needed_train"].startswith(("None: ", "About ", "More than "))
    assert glued["standin_speed_mode"] == ("draws every axle's speed on its own"
                                           if design.speed_per == "axle"
                                           else "runs one speed per train")
    assert "Figure" in glued["fig_r2_trains"]


@pytest.mark.chapter
def test_pass_level_numbers_are_the_committed_study(glued):
    from squeal.studies import coverage

    study = coverage.load_passes_results()
    table = coverage.passes_coverage_table(study)
    widths = coverage.width_ratio_summary(study)
    assert glued["pass_campaigns"] == table.loc[("passes", "block"), "n_campaigns"] >= 200
    assert math.isclose(glued["beta_cov_passes_pass_study"],
                        100 * table.loc[("passes", "block"), "beta_coverage"])
    assert math.isclose(glued["width_ratio_median"], widths.loc["block", "ratio_median"])
    assert glued["width_ratio_p05"] <= glued["width_ratio_median"] <= glued["width_ratio_p95"]
    row = table.loc[("passes", "block")]
    z = (row["beta_coverage"] - jackknife.CONFIDENCE) / row["beta_coverage_mc_se"]
    assert glued["pass_coverage_reading"].startswith(
        "within" if abs(z) < 1 else "short of" if z < 0 else "above")
    assert math.isclose(glued["pass_se_over_sd"], row["beta_se_median"] / row["beta_sd"])
