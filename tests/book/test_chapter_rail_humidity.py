"""The chapter "Humidity at the rail", as the book executes it; its glued numbers are the
library's rail-humidity study of the same synthetic station."""

from __future__ import annotations

import math

import pytest
from chapter_runner import chapter_parameters, run_chapter

from squeal.analysis import railhumidity
from squeal.physics import railtemperature
from squeal.stats import fitting
from squeal.studies import synthetic, synthetic_station

BOOK = chapter_parameters("rail-humidity")


@pytest.fixture(scope="module")
def glued():
    return run_chapter("rail-humidity")


@pytest.mark.chapter
def test_rail_humidity_on_the_synthetic_station_is_the_librarys(glued, tmp_path):
    days = synthetic.simulate_days(seed=0, n_days=BOOK["standin_days"])
    kappa = synthetic.truth_parameters()["kappa"]
    station = synthetic_station.write_half_hourly_file(
        tmp_path / "station.txt", days[["date", "rh_percent"]].iloc[:BOOK["station_days"]],
        "Australia/Adelaide", seed=BOOK["station_seed"])
    study = railhumidity.rail_humidity_study(
        station, "Australia/Adelaide", railtemperature.RailTemperatureAssumption(15.0, 2.0),
        fitting.fit_squeal_model(days, kappa, method="mle"))
    for key, value in study.as_dict().items():
        assert math.isclose(glued[f"rail_{key}"], value, rel_tol=1e-9), key
    n_days = BOOK["station_days"]
    assert glued["station_days"] == n_days and glued["rail_n_observations"] == n_days * 48
    assert glued["station_rh_consistency"] <= 0.5 + 1e-9  # RH written to whole percent
    # a sun-warmed rail is drier by day, a radiatively cooled one wetter at night
    assert glued["rail_mean_day_difference"] < 0 < glued["rail_mean_night_difference"]
    assert 0 < glued["rail_condensing_share"] < 1
    assert glued["rail_mean_p_rail"] < glued["rail_mean_p_air"]
    assert glued["rail_p_ratio_min"] <= glued["rail_p_ratio_max"] < 1
    assert glued["rail_daily_diff_word"] == ("drier" if glued["rail_mean_daily_difference"] < 0
                                             else "wetter")
    assert "Figure" in glued["fig_rail_rh"]


@pytest.mark.chapter
def test_the_command_lines_day_table_is_shown_with_its_account(glued):
    # the rail's day table of `squeal days --rh-at rail`, its days and passes, and the
    # observations it read as saturated (a count within the half-hours it read)
    assert glued["cli_days"] > 0 and glued["cli_passes"] > glued["cli_days"]
    assert 0 <= glued["cli_dew_observations"] < glued["cli_observations"]
