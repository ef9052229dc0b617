"""The pass-level fit of eq (16) (squeal.passfit, ``squeal fit --method passes``)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from cli_runner import squeal

from squeal import models
from squeal.errors import SquealError
from squeal.stats import passfit, speedthreshold
from squeal.studies import recovery, synthetic

SD_SPEED = 14.3


def threshold_passes(seed: int, n_days: int = 300, per_day: int = 400, scatter: float = 0.03,
                     alpha: float = 1.19, beta: float = -1.2, trains: int = 8):
    """Passes of the literal complex model: each day a humidity and a normal friction scatter
    (independent from day to day), trains of one speed each (+-1 km/h per axle)."""
    rng = np.random.default_rng(seed)
    rh_day = rng.uniform(30, 95, n_days)
    mu_day = 0.6 - 0.0022 * rh_day + scatter * rng.standard_normal(n_days)
    day = np.repeat(np.arange(n_days), per_day)
    train = np.repeat(np.arange(n_days * trains), per_day // trains)
    v_train = np.abs(rng.normal(37.2, SD_SPEED, n_days * trains))
    speed = np.maximum(v_train[train] + rng.normal(0, 1.0, train.size), 0.1)
    v_star = models.threshold_speed_kmh(mu_day, models.PAPER_MODEL.replace(
        alpha=alpha, beta=beta, sd_speed_kmh=SD_SPEED))
    squeal_ = speed < v_star[day]
    return speed, squeal_, day + 17_000, rh_day[day], train


def test_recovers_alpha_beta_within_three_standard_errors():
    v, s, d, h, train = threshold_passes(1)
    fit = passfit.fit_passes(v, s, d, h, train, interval="days")
    sd = float(v.std(ddof=1))
    # the model's threshold uses sigma_V = 14.3; the fit uses the passes' own spread
    alpha = 1.19 * SD_SPEED / sd
    beta = -1.2 * SD_SPEED / sd
    assert abs(fit.alpha - alpha) < 3 * fit.alpha_se
    assert abs(fit.beta - beta) < 3 * fit.beta_se
    assert fit.n_trains == 2400 and fit.n_days == 300
    # the independent-passes error ignores that a day's passes share its friction
    assert fit.se_independent_passes[1] < fit.beta_se / 3


def test_the_speed_cap_changes_nothing():
    """The probit of the passes below the cap is the probit of all passes."""
    v, s, d, h, train = threshold_passes(2, n_days=120)
    fit = passfit.fit_passes(v, s, d, h, train, interval="days")
    c_all, _ = speedthreshold.probit_fit(s, np.column_stack([np.ones_like(v), v, h]))
    assert fit.n_passes_in_probit < v.size
    assert np.allclose(fit.coefficients_probit, c_all, rtol=1e-5, atol=1e-7)


def test_alpha_beta_from_the_probit_invert_the_threshold():
    c = np.array([15.0, -1.5, 0.08])
    a, b = passfit.alpha_beta_of(c, SD_SPEED, 0.6, -0.0022)
    h = np.array([0.0, 50.0, 100.0])
    midpoint = -(c[0] + c[2] * h) / c[1]
    model = models.PAPER_MODEL.replace(alpha=float(a), beta=float(b), sd_speed_kmh=SD_SPEED)
    assert np.allclose(models.threshold_speed_kmh(0.6 - 0.0022 * h, model),
                       midpoint)


def test_trains_stay_whole_in_the_day_they_started():
    day = np.array([5, 5, 6, 6, 6, 7])
    train = np.array(["a", "a", "a", "b", "b", "c"])
    assert passfit.train_start_day(day, train).tolist() == [5, 5, 5, 6, 6, 7]
    assert passfit.train_start_day(day, None).tolist() == day.tolist()


def test_jackknife_kinds_share_the_estimate():
    v, s, d, h, train = threshold_passes(3, n_days=250)
    fits = passfit.fit_passes_intervals(v, s, d, h, train)
    assert {f.beta for f in fits.values()} == {fits["block"].beta}
    assert fits["month"].n_blocks >= 6 and fits["days"].n_blocks == 0
    assert fits["block"].block_days >= 1


@pytest.mark.parametrize("change, fragment", [
    (lambda v, s, h: (v, np.zeros_like(s), h), "both squealing and quiet"),
    (lambda v, s, h: (v, s, np.full_like(h, 50.0)), "different humidity"),
    (lambda v, s, h: (v, s, np.where(np.arange(h.size) == 3, np.nan, h)), "humidity of every"),
])
def test_unfittable_passes_are_one_line(change, fragment):
    v, s, d, h, train = threshold_passes(4, n_days=30)
    v, s, h = change(v, s, h)
    with pytest.raises(SquealError, match=fragment):
        passfit.fit_passes(v, s, d, h, train, interval="days")


def test_the_target_is_the_generating_value_without_rain_and_close_to_it_with():
    design = synthetic.CampaignDesign()
    dry = dataclasses.replace(design, rain_friction_drop=0.0)
    assert recovery.passes_target(dry, 730) == pytest.approx((1.19, -1.2), abs=1e-9)
    a, b = recovery.passes_target(design, 730)
    assert 1e-4 < abs(b + 1.2) < 0.01 and abs(a - 1.19) < 0.01


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trains") / "c"
    status, _, err = squeal("simulate", "--out", folder, "--seed", 5, "--years", 1,
                            "--speed-per", "train")
    assert status == 0, err
    return folder


def test_fit_method_passes_on_a_per_train_campaign(campaign):
    status, out, err = squeal("fit", "--passes", campaign / "passes.parquet", "--weather",
                              campaign / "weather.csv", "--method", "passes", "--json")
    assert status == 0, err
    r = json.loads(out)
    assert r["method"] == "passes" and r["synthetic_input"] is True
    assert r["n_passes_read"] == r["n_passes_fitted"] and r["n_trains"] > 3000
    for name in ("alpha", "beta"):
        assert abs(r[name] - r["truth"][name]) < 3 * r[f"{name}_se"]
        assert r[f"{name}_se"] > 3 * r[f"{name}_se_independent_passes"]
    assert r["target"]["beta"] == pytest.approx(-1.2, abs=0.01)
    assert r["kappa"] == pytest.approx(37.2 / (2**0.5 * 14.3), rel=0.02)
    assert r["interval"] == "block" and r["n_blocks"] >= 8
    status, text, err = squeal("fit", "--passes", campaign / "passes.parquet", "--weather",
                               campaign / "weather.csv", "--method", "passes")
    assert status == 0 and "Pass-level fit" in text and "SYNTHETIC" in text
    assert f"{r['beta']:.4f}" in text


def test_a_csv_without_train_ids_fits_each_pass_on_its_day(campaign, tmp_path):
    p = pd.read_parquet(campaign / "passes.parquet")
    p = p[p["timestamp"] < p["timestamp"].iloc[0] + pd.Timedelta(days=200)]
    p[["timestamp", "speed_kmh", "squeal"]].to_csv(tmp_path / "p.csv", index=False)
    status, out, err = squeal("fit", "--passes", tmp_path / "p.csv", "--weather",
                              campaign / "weather.csv", "--method", "passes", "--json",
                              "--interval", "days")
    assert status == 0, err
    r = json.loads(out)
    assert r["n_trains"] == 0 and r["synthetic_input"] is False and r["truth"] is None


@pytest.mark.parametrize("extra, fragment", [
    (("--by", "site"), "one site's passes file"),
    (("--plot", "x.png"), "--plot is for the bins and mle fits"),
    (("--holdout-from", "2017-06-01"), "--holdout-from is for the bins and mle fits"),
])
def test_options_of_the_daily_fits_are_refused(campaign, extra, fragment):
    status, _, err = squeal("fit", "--passes", campaign / "passes.parquet", "--weather",
                            campaign / "weather.csv", "--method", "passes", *extra)
    assert status == 2 and fragment in err and len(err.strip().splitlines()) == 1
