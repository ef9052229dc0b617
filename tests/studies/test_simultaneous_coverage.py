"""Simultaneous coverage over seeds (squeal.studies.simultaneous_coverage): the scoring of a small
hand-made table
whose answers are worked out by hand, and the rows parsed from a real ``squeal fit --by site
--json`` run, whose covers flags must agree with its own interval ends and targets."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from cli_runner import squeal

from squeal.errors import SquealError
from squeal.io import network
from squeal.studies import simultaneous_coverage


def _row(seed, site, a_cov=True, b_cov=True, j_cov=True, beta=-1.2):
    return {"seed": seed, "site": site, "method": "bins", "target_alpha": 1.2,
            "target_beta": -1.2, "alpha": 1.2, "beta": beta, "alpha_se": 0.05, "beta_se": 0.1,
            "alpha_lo": 1.1, "alpha_hi": 1.3, "beta_lo": beta - 0.2, "beta_hi": beta + 0.2,
            "alpha_covers": a_cov, "beta_covers": b_cov, "joint_covers": j_cov, "error": ""}


def hand_frame() -> pd.DataFrame:
    """Four seeds, two sites. A misses beta at seed 0 (its joint region too); B misses alpha
    at seed 1 and its joint region at seed 0. A's betas deviate from the target by -0.4,
    0.1, -0.1, 0.0 (standard errors 0.1)."""
    rows = [_row(0, "A", b_cov=False, j_cov=False, beta=-1.6), _row(1, "A", beta=-1.1),
            _row(2, "A", beta=-1.3), _row(3, "A", beta=-1.2),
            _row(0, "B", j_cov=False), _row(1, "B", a_cov=False), _row(2, "B"), _row(3, "B")]
    return pd.DataFrame(rows)


def test_rates_worked_out_by_hand():
    sites = hand_frame()
    cov = simultaneous_coverage.site_coverage(sites).loc["bins"]
    assert cov.loc["A", "beta_coverage"] == 0.75 and cov.loc["A", "alpha_coverage"] == 1.0
    assert cov.loc["B", "alpha_coverage"] == 0.75 and cov.loc["B", "both_coverage"] == 0.75
    assert cov.loc["A", "both_coverage_mc_se"] == pytest.approx(math.sqrt(0.75 * 0.25 / 4))
    checks = simultaneous_coverage.check_rates(sites).loc["bins"]
    # the check fails at seeds 0 (A) and 1 (B): 2 of 4
    assert checks["pass_rate"] == 0.5 and checks["pass_rate_se"] == pytest.approx(0.25)
    assert (checks["n_site_misses"], checks["n_both_miss"]) == (2, 0)
    # independent sites would pass 0.75 x 0.75; delta method: sqrt(2 x 0.75^2 x 0.1875 / 4)
    assert checks["independent_rate"] == pytest.approx(0.5625)
    assert checks["independent_rate_se"] == pytest.approx(math.sqrt(2 * 0.5625 * 0.1875 / 4))
    # both joint misses fall at seed 0: 3 of 4 pass, more than the product 0.5625
    assert checks["joint_pass_rate"] == 0.75
    assert checks["joint_independent_rate"] == pytest.approx(0.5625)
    sites.loc[(sites["seed"] == 1) & (sites["site"] == "A"), "beta_se"] = 0.05  # t = 2 there
    pos = simultaneous_coverage.seed_position(sites, seed=0, site="A").loc["bins"]
    # deviations -0.4, 0.1, -0.1, 0.0: mean -0.1, sum of squares about it 0.14, sd sqrt(0.14/3)
    assert pos["beta_deviation"] == pytest.approx(-0.4)
    assert pos["beta_deviation_sd"] == pytest.approx(math.sqrt(0.14 / 3))
    assert pos["beta_z"] == pytest.approx(-0.4 / math.sqrt(0.14 / 3))
    assert pos["beta_share_as_far"] == 0.25 and pos["beta_t"] == pytest.approx(-4.0)
    assert pos["beta_se_share_below"] == 0.25 and pos["beta_t_share_as_far"] == 0.25
    assert not pos["check_passes"]
    assert simultaneous_coverage.seed_position(sites, seed=2, site="A").loc["bins", "check_passes"]


def test_one_more_miss_lowers_the_pass_rate():
    sites = hand_frame()
    before = simultaneous_coverage.check_rates(sites).loc["bins", "pass_rate"]
    sites.loc[(sites["seed"] == 3) & (sites["site"] == "B"), "beta_covers"] = False
    after = simultaneous_coverage.check_rates(sites).loc["bins", "pass_rate"]
    assert after == before - 0.25
    # a second miss at a seed that already fails changes nothing
    sites.loc[(sites["seed"] == 0) & (sites["site"] == "B"), "alpha_covers"] = False
    assert simultaneous_coverage.check_rates(sites).loc["bins", "pass_rate"] == after


def test_pooled_coverage_and_the_report():
    sites = hand_frame()
    pooled = pd.DataFrame({"seed": [0, 1, 2, 3], "method": "bins",
                           "beta_covers": [True, False, True, True]})
    check = simultaneous_coverage.simultaneous_coverage_summary(sites, pooled, reference_site="A")
    assert check.to_frame().loc["bins", "pooled_beta_coverage"] == 0.75
    text = str(check)
    assert "SYNTHETIC" in text and "seeds 0-3" in text
    out = json.loads(check.to_json())
    assert [r["site"] for r in out["sites"]] == ["A", "B"]
    assert out["checks"][0]["pass_rate"] == 0.5 and out["reference_site"] == "A"


def test_seeds_of_unlike_sites_are_refused():
    sites = hand_frame().iloc[:-1]  # site B missing at seed 3
    with pytest.raises(SquealError, match="same sites"):
        simultaneous_coverage.check_rates(sites)


@pytest.fixture(scope="module")
def short_network_fit(tmp_path_factory):
    out = tmp_path_factory.mktemp("exact") / "N"
    sim = squeal("simulate", "--sites", "3", "--years", "1", "--seed", "4", "--out", out)
    assert sim.returncode == 0, sim.stderr
    fit = squeal("fit", "--passes", out / "passes", "--weather", out / "weather.csv",
                 "--sites", out / "sites.csv", "--by", "site", "--json")
    assert fit.returncode == 0, fit.stderr
    return json.loads(fit.stdout), network.read_truth(out / "truth.json")


def test_rows_of_a_real_run_agree_with_their_intervals(short_network_fit):
    out, truth = short_network_fit
    rows = simultaneous_coverage.site_rows(out, seed=4, method="bins")
    assert [r["site"] for r in rows] == ["S01", "S02", "S03"]
    for r, s in zip(rows, out["sites"], strict=True):
        target = truth["sites"][r["site"]]["targets"]["bins"]
        assert (r["target_alpha"], r["target_beta"]) == (target["alpha"], target["beta"])
        assert r["alpha_lo"] < r["alpha"] < r["alpha_hi"]
        assert r["beta_lo"] < r["beta"] < r["beta_hi"]
        assert r["alpha_covers"] == (r["alpha_lo"] <= r["target_alpha"] <= r["alpha_hi"])
        assert r["beta_covers"] == (r["beta_lo"] <= r["target_beta"] <= r["beta_hi"])
        # the joint region: |level - (a + b mu_bar)| <= q se_level and |b - beta| <= q se_beta
        level = r["target_alpha"] + r["target_beta"] * s["mu_bar"]
        q = s["joint_quantile"]
        inside = (abs(level - s["level"]) <= q * s["level_se"]
                  and abs(r["target_beta"] - r["beta"]) <= q * r["beta_se"])
        assert r["joint_covers"] == inside
        assert r["error"] == "" and set(r) == set(simultaneous_coverage.SITE_COLUMNS)
    p = simultaneous_coverage.pooled_row(out, seed=4, method="bins")
    assert p["target_beta"] == truth["pooled_target"]["beta"]
    assert p["beta_covers"] == (p["beta_lo"] <= p["target_beta"] <= p["beta_hi"])


def test_a_site_without_a_fit_is_a_miss(short_network_fit):
    out, _ = short_network_fit
    broken = json.loads(json.dumps(out))
    broken["sites"][1] = {"site": "S02", "error": "no squeal", "tz": "UTC"}
    rows = simultaneous_coverage.site_rows(broken, seed=4, method="bins")
    assert rows[1]["error"] == "no squeal" and not rows[1]["alpha_covers"]
    assert math.isnan(rows[1]["beta"])
    del broken["sites"][0]["target"]
    with pytest.raises(SquealError, match="no target"):
        simultaneous_coverage.site_rows(broken, seed=4, method="bins")


def test_seed_table_shows_one_seed():
    table = simultaneous_coverage.seed_table(hand_frame(), seed=0)
    assert list(table.index) == [("bins", "A"), ("bins", "B")]
    assert list(table["covers: α β joint"]) == ["yes NO NO", "yes yes NO"]
    assert table.loc[("bins", "A"), "β"] == "\N{MINUS SIGN}1.600"
    assert table.loc[("bins", "A"), "β interval"] == "[\N{MINUS SIGN}1.800, \N{MINUS SIGN}1.400]"
    with pytest.raises(SquealError, match="no rows at seed 9"):
        simultaneous_coverage.seed_table(hand_frame(), seed=9)


def test_interval_distance_is_beyond_one_exactly_where_the_interval_misses():
    sites = hand_frame()
    d = simultaneous_coverage.interval_distance(sites, "beta")
    assert d.iloc[0] == pytest.approx(-0.4 / 0.2) and d.iloc[1] == pytest.approx(0.5)
    inside = (sites["beta_lo"] <= sites["target_beta"]) & (sites["target_beta"] <= sites["beta_hi"])
    assert ((d.abs() <= 1) == inside).all()
