"""The synthetic stand-in campaign (squeal.studies.synthetic, squeal simulate)."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from squeal import cli, models
from squeal.io import daytable
from squeal.paper import paper_value
from squeal.studies import campaign_files, synthetic

DESIGN = synthetic.CampaignDesign()

ADELAIDE = "Australia/Adelaide"
N_DAYS = 45
SQUEAL = Path(sys.executable).with_name("squeal")


@pytest.fixture(scope="module")
def campaign():
    return synthetic.simulate_campaign(seed=7, n_days=N_DAYS, progress=False)


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_truth_is_the_papers_model(campaign):
    truth = campaign.truth
    assert truth["synthetic"] is True
    for name in ("alpha", "beta", "mu_intercept", "mu_slope_per_rh_percent",
                 "mean_speed_kmh", "sd_speed_kmh"):
        assert truth[name] == paper_value(name)
    assert truth["kappa"] == pytest.approx(1.8395, abs=1e-4)
    json.dumps(truth)  # plain Python values only


def test_speed_law_matches_the_paper_and_is_positive(campaign):
    speed = campaign.passes["speed_kmh"].to_numpy()
    assert speed.min() > 0
    assert speed.mean() == pytest.approx(37.2, abs=0.3)
    assert speed.std(ddof=1) == pytest.approx(14.3, abs=0.3)
    loc, scale = synthetic.truncated_normal_parameters(37.2, 14.3)
    assert loc < 37.2 < loc + 0.5 and scale > 14.3


def test_about_2100_axle_passes_a_day_in_trains(campaign):
    per_day = campaign.days["n_passes"].to_numpy()
    assert per_day.mean() == pytest.approx(2100, rel=0.08)
    assert per_day.std() > 100  # trains make the daily count vary
    trains = campaign.passes.groupby("train_id")
    assert trains["direction"].nunique().max() == 1  # a train runs one way
    assert trains.size().median() > 100  # freight trains of many axles
    assert campaign.passes["timestamp"].is_monotonic_increasing


def test_squeal_follows_the_complex_model_rule(campaign):
    days = campaign.days.set_index("date")
    passes = campaign.passes
    day = passes["timestamp"].dt.tz_localize(None).dt.normalize()
    v_star = models.threshold_speed_kmh(days.loc[day, "mu"].to_numpy(), DESIGN.model)
    speed = passes["speed_kmh"].to_numpy()
    squeal = passes["squeal"].to_numpy()
    # recorded speeds are rounded to 0.1 km/h; the rule acted on the exact speed
    assert (speed[squeal] <= v_star[squeal] + 0.05).all()
    assert (speed[~squeal] >= v_star[~squeal] - 0.05).all()
    assert 0.02 < squeal.mean() < 0.06
    level = passes["level_db"].to_numpy()
    assert (level[squeal] >= 90).all() and np.isnan(level[~squeal]).all()


def test_friction_is_eq14_plus_zero_mean_scatter(campaign):
    days = campaign.days
    eq14 = models.friction_from_humidity(days["rh_percent"])
    scatter = days["mu"] - eq14
    parts = days[["contamination", "rain_term", "rail_temperature_term", "traffic_mix_term"]]
    assert np.allclose(scatter, parts.sum(axis=1))
    assert abs(scatter.mean()) < 0.03 and 0.005 < scatter.std() < 0.06


def test_exact_probability_is_close_to_the_closed_form():
    mu = np.linspace(0.38, 0.6, 23)  # RH 100 % to 0 % by eq (14)
    exact = synthetic.squeal_probability_per_pass(mu)
    closed = models.squeal_probability_complex(mu, DESIGN.alpha, DESIGN.beta, DESIGN.model.kappa)
    assert np.abs(exact - closed).max() < 0.002
    assert exact[-1] < closed[-1] and exact[0] > closed[0]  # truncation tilts the curve
    assert np.all(np.diff(exact) < 0)  # more friction, less squeal
    # a Monte Carlo check of the generator's own rule
    speeds = synthetic._speed_kmh(np.random.default_rng(0), 400_000, synthetic.CampaignDesign())
    v_star = models.threshold_speed_kmh(0.49, DESIGN.model)
    mc = (speeds < v_star).mean()
    assert mc == pytest.approx(float(synthetic.squeal_probability_per_pass(0.49)), abs=0.001)


def test_same_seed_gives_identical_files_other_seed_differs(tmp_path):
    hashes = {}
    for run, seed in (("a", 3), ("b", 3), ("c", 4)):
        c = synthetic.simulate_campaign(seed=seed, n_days=20, progress=False)
        paths = {}
        paths |= {f"{k}.pq": v for k, v in campaign_files.write_campaign(
            c, tmp_path / run / "pq", progress=False).items()}
        paths |= {f"{k}.csv": v for k, v in campaign_files.write_campaign(
            c, tmp_path / run / "csv", format="csv", weather="half-hourly",
            progress=False).items()}
        hashes[run] = {k: sha256(v) for k, v in paths.items()}
    assert hashes["a"] == hashes["b"]
    assert hashes["a"]["passes.pq"] != hashes["c"]["passes.pq"]
    assert hashes["a"]["passes.csv"] != hashes["c"]["passes.csv"]


def test_written_campaign_reads_back_with_exact_accounting(campaign, tmp_path):
    for fmt in ("parquet", "csv"):
        paths = campaign_files.write_campaign(campaign, tmp_path / fmt, format=fmt, progress=False)
        table = daytable.load_days(paths["passes"], paths["weather"], tz=ADELAIDE)
        assert table.accounting_holds()
        assert table.n_passes_read == len(campaign.passes) == table.n_passes_used
        assert table.n_days_without_weather == 0
        truth = campaign.days[campaign.days["n_passes"] > 0].reset_index(drop=True)
        assert table.days["n_passes"].tolist() == truth["n_passes"].tolist()
        assert table.days["n_squeal"].tolist() == truth["n_squeal"].tolist()
        assert table.days["rh_percent"].tolist() == truth["rh_percent"].tolist()


def test_half_hourly_weather_reads_back_close_to_the_daily_means(campaign, tmp_path):
    paths = campaign_files.write_campaign(campaign, tmp_path, format="parquet",
                                     weather="half-hourly", progress=False)
    table = daytable.load_days(paths["passes"], paths["weather"], tz=ADELAIDE)
    assert table.weather_format == "sub-daily"
    diff = table.days["rh_percent"].to_numpy() - campaign.days["rh_percent"].to_numpy()
    assert np.abs(diff).max() < 0.1  # rounding of the half-hourly values to 0.1 %


def test_simulate_days_shares_the_day_level_truth(campaign):
    days = synthetic.simulate_days(seed=7, n_days=N_DAYS)
    assert list(days.columns[:5]) == list(daytable.DAY_COLUMNS)
    assert days["rh_percent"].tolist() == campaign.days["rh_percent"].tolist()
    assert days["n_passes"].tolist() == campaign.days["n_passes"].tolist()
    assert np.allclose(days["mu"], campaign.days["mu"])
    assert (days["n_squeal"] <= days["n_passes"]).all()


def test_the_same_seed_and_length_give_the_same_days_and_another_length_does_not():
    """data/README.md, Randomness: the days' RH is shared only for the same number of days."""
    first, again = synthetic.simulate_days(seed=0, n_days=91), synthetic.simulate_days(0, 91)
    pd.testing.assert_frame_equal(first, again)
    longer = synthetic.simulate_days(seed=0, n_days=1096).iloc[:91]
    assert first["date"].tolist() == longer["date"].tolist()
    rh_diff = np.abs(first["rh_percent"].to_numpy() - longer["rh_percent"].to_numpy())
    assert rh_diff.max() == pytest.approx(11.1, abs=0.05) and rh_diff.argmax() == 0
    assert np.flatnonzero(rh_diff > 0).max() == 26  # gone after 27 days
    assert np.abs(first["mu"].to_numpy() - longer["mu"].to_numpy()).max() == pytest.approx(
        0.094, abs=0.0005)
    assert (first["n_passes"].to_numpy() != longer["n_passes"].to_numpy()).all()


def test_simulate_days_counts_are_binomial_on_average():
    days = synthetic.simulate_days(seed=1, n_days=2000)
    expected = (days["n_passes"] * days["p_squeal"]).sum()
    observed = days["n_squeal"].sum()
    assert abs(observed - expected) < 4 * np.sqrt(expected)
    z = (days["n_squeal"] - days["n_passes"] * days["p_squeal"]) / np.sqrt(
        days["n_passes"] * days["p_squeal"] * (1 - days["p_squeal"]))
    assert z.std() == pytest.approx(1.0, abs=0.06)
    assert days["mean_speed_kmh"].mean() == pytest.approx(37.2, abs=0.05)


def test_years_sets_the_length():
    design = synthetic.CampaignDesign()
    assert synthetic.n_days_of_years(3, design) == 1095
    assert synthetic.n_days_of_years(1, design) == 365
    assert synthetic.n_days_of_years(0.1, design) == 37


def test_simulate_command_is_quiet_when_piped(tmp_path):
    out = tmp_path / "sim"
    result = subprocess.run([str(SQUEAL), "simulate", "--out", str(out), "--seed", "1",
                             "--years", "0.05", "--format", "csv"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "\r" not in result.stderr and "it/s" not in result.stderr
    assert result.stderr.strip().endswith("synthetic axle passes over 18 days")
    assert result.stdout.split() == [str(out / "passes.csv"), str(out / "weather.csv"),
                                     str(out / "truth.json")]
    table = daytable.load_days(out / "passes.csv", out / "weather.csv")
    assert table.accounting_holds() and len(table.days) == 18


def test_simulate_command_rejects_bad_arguments(tmp_path, capsys):
    assert cli.main(["simulate", "--out", str(tmp_path), "--years", "0"]) == 2
    assert "must be > 0" in capsys.readouterr().err
    assert cli.main(["simulate", "--out", str(tmp_path), "--format", "xlsx"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_campaign_tables_have_documented_columns(campaign):
    assert list(campaign.passes.columns) == ["timestamp", "speed_kmh", "squeal", "level_db",
                                             "train_id", "axle_id", "direction"]
    assert list(campaign.weather.columns) == ["date", "rh_percent"]
    assert isinstance(campaign.passes["timestamp"].dtype, pd.DatetimeTZDtype)


def test_figure5_functions_draw_the_daily_series(campaign):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from squeal import plotting

    days = campaign.days
    ax_rh, ax_sq = plotting.plot_humidity_and_squeal_over_time(days)
    assert "RH [%]" in ax_rh.get_ylabel() and "[1/day]" in ax_sq.get_ylabel()
    assert np.array_equal(ax_sq.lines[0].get_ydata(), days["n_squeal"].to_numpy())
    ax = plotting.plot_squeal_events_vs_humidity(days)
    offsets = ax.collections[0].get_offsets()
    assert np.allclose(offsets[:, 0], days["rh_percent"]) and len(offsets) == N_DAYS
    assert "[%]" in ax.get_xlabel()
    plt.close("all")


def _frame_hash(frame: pd.DataFrame) -> str:
    """First 16 hex digits of the SHA-256 of a table's column names, dtypes, index and values."""
    digest = hashlib.sha256(repr([(c, str(t)) for c, t in frame.dtypes.items()]).encode())
    digest.update(pd.util.hash_pandas_object(frame, index=True).to_numpy().tobytes())
    return digest.hexdigest()[:16]


#: simulate_days(seed, n, design) and one simulate_campaign as the code of 4b1288b made them
#: (before simulate_days drew only the trains' days and axles and built one table): a faster
#: generator must give byte-identical tables for the same seed.
SIMULATE_DAYS_HASHES = {
    "default-0-40": "03be5080a21065c5",
    "default-0-365": "257fc47a7e0b9413",
    "default-0-1096": "3522e7e14382ac63",
    "default-7-40": "3fad29d8767e804f",
    "default-7-365": "2da8799ce7176ee7",
    "default-7-1096": "579b312689fe8c3c",
    "default-1000-40": "3391eb2eca63ed40",
    "default-1000-365": "685b519f1408df78",
    "default-1000-1096": "f3fabe6cd034a667",
    "scatter3-0-40": "f4f1746e00ef81e9",
    "scatter3-0-365": "75abcdd0467613eb",
    "scatter3-0-1096": "e79db4951604e4ae",
    "scatter3-7-40": "f83a38ce9ab13998",
    "scatter3-7-365": "9d5b8d988a74e8d6",
    "scatter3-7-1096": "8b41218b1534471a",
    "scatter3-1000-40": "9d42bec1a792f309",
    "scatter3-1000-365": "cb6a3bd01746702a",
    "scatter3-1000-1096": "c12951c147b0cb0b",
    "sparse-0-40": "e1f66abefbe9adc3",
    "sparse-0-365": "2476178281ab17e0",
    "sparse-0-1096": "e5663b29a58d8edc",
    "sparse-7-40": "1778a4f15bdf4e8b",
    "sparse-7-365": "ed8ad47cdf566dfc",
    "sparse-7-1096": "a6eb3dcf8879c988",
    "sparse-1000-40": "6e619518afcb82d8",
    "sparse-1000-365": "403db51fe3e209af",
    "sparse-1000-1096": "f17de5c16181b578",
}
CAMPAIGN_HASHES = {"passes": "ac82ffdf7610b418", "days": "1113b844cde1cbe9",
                   "weather": "3f9124bc8257af0a"}


@pytest.mark.parametrize("key", sorted(SIMULATE_DAYS_HASHES))
def test_simulate_days_is_byte_identical_to_the_slower_code_it_replaced(key):
    import dataclasses

    from squeal.studies import recovery

    name, seed, n_days = key.split("-")
    design = {"default": DESIGN, "scatter3": recovery.scaled_scatter_design(DESIGN, 3.0),
              "sparse": dataclasses.replace(DESIGN, axle_passes_per_day=120.0,
                                            passenger_trains_per_week=3.0)}[name]
    days = synthetic.simulate_days(int(seed), int(n_days), design=design)
    assert _frame_hash(days) == SIMULATE_DAYS_HASHES[key]


def test_simulate_campaign_is_byte_identical_to_the_code_before_the_fast_paths():
    c = synthetic.simulate_campaign(seed=3, n_days=60, progress=False)
    assert {"passes": _frame_hash(c.passes), "days": _frame_hash(c.days),
            "weather": _frame_hash(c.weather)} == CAMPAIGN_HASHES


def test_simulate_days_counts_the_passes_of_the_full_trains_table():
    """The fast path's passes per day equal those of every train (_trains, sorted by time)."""
    import dataclasses

    sparse = dataclasses.replace(DESIGN, axle_passes_per_day=120.0)
    for seed, design in ((0, DESIGN), (5, sparse)):
        dates = synthetic.campaign_dates(design, 200)
        trains = synthetic._trains(synthetic._streams(seed)["traffic"], dates, design)
        per_day = np.bincount(trains["day"], weights=trains["axles"], minlength=200)
        days = synthetic.simulate_days(seed, 200, design=design)
        assert days["n_passes"].tolist() == per_day[per_day > 0].astype(int).tolist()
        assert days["date"].tolist() == list(dates[per_day > 0])


#: SHA-256 of the files of simulate_campaign(seed=3, n_days=60) written by the code of
#: 4b1288b (before the passes were sorted as arrays and the direction made from a dictionary).
CAMPAIGN_FILE_HASHES = {
    ("parquet", "passes.parquet"):
        "cdb4fee557d1148dded9ba0b2533a706035dbedecd55ec77b7deb601b153f7e4",
    ("csv", "passes.csv"): "1f5c56b4ef95337f2121233b7ceae289556ed2d44702d3ab03deebed727e7f03",
    ("csv", "weather.csv"): "b3e0c05709d4763141727b3a2d4ac20729dc9047caeb5e3fe59a7c9be342525c",
}


def test_written_campaign_files_are_byte_identical_to_the_code_before_the_fast_paths(tmp_path):
    c = synthetic.simulate_campaign(seed=3, n_days=60, progress=False)
    for fmt in ("parquet", "csv"):
        campaign_files.write_campaign(c, tmp_path / fmt, format=fmt, progress=False)
    for (fmt, name), expected in CAMPAIGN_FILE_HASHES.items():
        assert sha256(tmp_path / fmt / name) == expected, (fmt, name)


@pytest.mark.parametrize("phi, sd, n", [(0.7, 0.45, 1096), (0.95, 0.02, 5000), (0.0, 1.0, 10),
                                        (-0.3, 2.0, 300), (0.5, 1.0, 1), (0.5, 1.0, 0)])
def test_ar1_series_is_bit_for_bit_scipys_lfilter(phi, sd, n):
    from scipy.signal import lfilter

    series = synthetic.ar1_series(np.random.default_rng(11), n, phi, sd)
    rng = np.random.default_rng(11)
    innovations = rng.normal(0.0, sd * np.sqrt(1.0 - phi**2), size=n)
    if n:
        innovations[0] = rng.normal(0.0, sd)
    np.testing.assert_array_equal(series, lfilter([1.0], [1.0, -phi], innovations))
    assert series.dtype == float and series.shape == (n,)
