"""Trains in the synthetic stand-in (``CampaignDesign.speed_per``, ``squeal simulate
--speed-per``): one speed per train, its axles scattered about it, the same law over passes."""

from __future__ import annotations

import dataclasses
import hashlib
import json

import numpy as np
import pytest
from cli_runner import squeal

from squeal.studies import recovery, speedlaw, synthetic

AXLE = dataclasses.replace(synthetic.CampaignDesign(), speed_per="axle")
TRAIN = dataclasses.replace(synthetic.CampaignDesign(), speed_per="train")


@pytest.fixture(scope="module")
def trains():
    return synthetic.simulate_campaign(seed=11, n_days=120, design=TRAIN, progress=False)


def test_the_axles_of_a_train_differ_only_by_the_within_train_spread(trains):
    p = trains.passes
    speed = p.groupby("train_id")["speed_kmh"]
    within, centre = speed.std(ddof=1), speed.mean()
    fast = centre > 20  # well above 0 km/h, where the truncation squeezes the axles
    rms = float(np.sqrt(np.mean(within[fast] ** 2)))
    assert rms == pytest.approx(TRAIN.within_train_sd_kmh, rel=0.05)
    assert within.max() < 3.0 * TRAIN.within_train_sd_kmh
    assert centre.std() > 10.0  # trains differ by far more than their axles


def test_speeds_over_passes_follow_the_sites_law_whatever_the_mode():
    """The Gaussian copula keeps every pass's score standard normal: its speed follows the
    truncated law exactly (checked on the scores, where the draws are exact normals)."""
    between, within = speedlaw.train_speed_scales(TRAIN)
    loc, scale = synthetic.truncated_normal_parameters(37.2, 14.3)
    assert between**2 + within**2 == pytest.approx(scale**2, rel=1e-12)
    z = np.linspace(-6, 6, 121)
    back = speedlaw.score_of_speed(speedlaw.speed_of_score(z, TRAIN), TRAIN)
    assert np.allclose(back, z, atol=1e-9)
    c = synthetic.simulate_campaign(seed=2, n_days=730, design=TRAIN, progress=False)
    v = c.passes["speed_kmh"].to_numpy()
    n_trains = c.passes["train_id"].nunique()  # about independent draws: one per train
    assert abs(v.mean() - 37.2) < 4 * 14.3 / np.sqrt(n_trains)
    assert abs(v.std(ddof=1) - 14.3) < 4 * 14.3 / np.sqrt(2 * n_trains)
    assert v.min() > 0


def test_per_pass_probability_and_targets_do_not_depend_on_the_mode():
    mu = np.linspace(0.3, 0.65, 8)
    assert np.array_equal(synthetic.squeal_probability_per_pass(mu, AXLE),
                          synthetic.squeal_probability_per_pass(mu, TRAIN))
    assert recovery.closed_form_target(AXLE, 365) == recovery.closed_form_target(TRAIN, 365)


def test_a_trains_squeal_probability_is_what_its_axles_show():
    """train_squeal_probability (simulate_days) against the axles simulate_campaign draws."""
    rng = np.random.default_rng(5)
    between, within = speedlaw.train_speed_scales(TRAIN)
    scale = synthetic.truncated_normal_parameters(37.2, 14.3)[1]
    v_star = 12.0
    mu = (v_star / (np.sqrt(2) * 14.3) - TRAIN.alpha) / TRAIN.beta
    for z_train in (-2.0, -1.8, -1.6):
        z = (between * z_train + within * rng.standard_normal(200_000)) / scale
        observed = np.mean(speedlaw.speed_of_score(z, TRAIN) < v_star)
        p = float(speedlaw.train_squeal_probability(mu, z_train, 0.0, TRAIN))
        assert abs(observed - p) < 4 * np.sqrt(p * (1 - p) / z.size) + 1e-9


def test_simulate_days_shares_the_trains_and_their_law():
    c = synthetic.simulate_campaign(seed=4, n_days=200, design=TRAIN, progress=False)
    days = synthetic.simulate_days(seed=4, n_days=200, design=TRAIN)
    assert days["n_passes"].tolist() == c.days["n_passes"].tolist()
    assert np.allclose(days["mu"], c.days["mu"])
    # same trains and speed scores: each day's count is drawn from the same law
    totals = [synthetic.simulate_days(s, 200, design=TRAIN)["n_squeal"].sum() for s in range(8)]
    campaign_totals = [synthetic.simulate_campaign(s, n_days=200, design=TRAIN, progress=False)
                       .days["n_squeal"].sum() for s in range(8)]
    expected = [float((d["n_passes"] * d["p_squeal"]).sum())
                for d in (synthetic.simulate_days(s, 200, design=TRAIN) for s in range(8))]
    for sim in (totals, campaign_totals):
        z = (np.sum(sim) - np.sum(expected)) / np.sqrt(np.sum(expected) * 200)  # per-train sd
        assert abs(z) < 4


def test_per_train_counts_are_over_dispersed_and_per_axle_ones_are_not():
    def dispersion(design):
        d = synthetic.simulate_days(seed=1, n_days=1096, design=design)
        n, y, p = d["n_passes"], d["n_squeal"], d["p_squeal"]
        return float(np.mean((y - n * p) ** 2 / (n * p * (1 - p))))

    assert dispersion(AXLE) < 1.3
    assert dispersion(TRAIN) > 20


def test_a_propensity_widens_the_per_pass_law_as_its_integral_says():
    design = dataclasses.replace(TRAIN, train_propensity_sd=0.1)
    mu = np.array([0.45, 0.55])
    p = synthetic.squeal_probability_per_pass(mu, design)
    assert not np.allclose(p, synthetic.squeal_probability_per_pass(mu, TRAIN))
    totals, expected = [], []
    for s in range(6):
        d = synthetic.simulate_campaign(s, n_days=150, design=design, progress=False).days
        totals.append(d["n_squeal"].sum())
        expected.append(float((d["n_passes"] * d["p_squeal"]).sum()))
    assert abs(np.sum(totals) - np.sum(expected)) < 4 * np.sqrt(np.sum(expected) * 300)


def test_the_same_seed_gives_the_same_files_and_the_manifest_says_how(tmp_path):
    def run(name, *extra):
        status, _, err = squeal("simulate", "--out", tmp_path / name, "--seed", 3,
                                "--years", 0.1, *extra)
        assert status == 0, err
        return {f: hashlib.sha256((tmp_path / name / f).read_bytes()).hexdigest()
                for f in ("passes.parquet", "weather.csv")}

    train = ("--speed-per", "train")
    assert run("a", *train) == run("b", *train) != run("c", "--speed-per", "axle")
    truth = json.loads((tmp_path / "a" / "truth.json").read_text())
    assert truth["speed_per"] == truth["manifest"]["speed_per"] == "train"
    assert truth["within_train_sd_kmh"] == truth["manifest"]["within_train_sd_kmh"] == 2.0
    assert truth["train_propensity_sd"] == 0.0 and "one speed per train" in truth["speed_law"]
    axle = json.loads((tmp_path / "c" / "truth.json").read_text())
    assert axle["manifest"]["speed_per"] == "axle" and axle["within_train_sd_kmh"] is None
    assert "passes" in truth["targets"] and truth["targets"]["passes"]["beta"] < 0


@pytest.mark.parametrize("args, fragment", [
    (("--speed-per", "axle", "--within-train-sd-kmh", "3"), "needs --speed-per train"),
    (("--speed-per", "axle", "--within-train-sd-kmh", "2.0"), "needs --speed-per train"),
    (("--speed-per", "axle", "--train-propensity-sd", "0"), "needs --speed-per train"),
    (("--speed-per", "train", "--within-train-sd-kmh", "20"), "less than the speed law"),
    (("--speed-per", "train", "--within-train-sd-kmh", "-1"), "must be >= 0"),
    (("--speed-per", "wagon"), "invalid choice"),
])
def test_bad_speed_options_are_one_line(tmp_path, args, fragment):
    status, out, err = squeal("simulate", "--out", tmp_path / "x", "--years", 0.05, *args)
    assert status == 2 and fragment in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_a_network_runs_trains_too(tmp_path):
    status, _, err = squeal("simulate", "--sites", 2, "--out", tmp_path / "n", "--years",
                            0.05, "--speed-per", "train")
    assert status == 0, err
    truth = json.loads((tmp_path / "n" / "truth.json").read_text())
    assert truth["manifest"]["speed_per"] == "train"
    assert all(s["speed_per"] == "train" for s in truth["sites"])


def test_the_design_refuses_unknown_modes_and_negative_spreads():
    with pytest.raises(ValueError, match="speed_per"):
        synthetic.CampaignDesign(speed_per="wagon")
    with pytest.raises(ValueError, match="within_train_sd_kmh"):
        synthetic.CampaignDesign(within_train_sd_kmh=-1.0)
    with pytest.raises(ValueError, match="train_propensity_sd"):
        synthetic.CampaignDesign(train_propensity_sd=float("nan"))
