"""squeal.studies.synthetic_station: the SYNTHETIC half-hourly station file, in the BoM layout, read
back through squeal.io.weather's BoM reader and checked with the csv module and math only."""

from __future__ import annotations

import csv
import math

import numpy as np
import pandas as pd
import pytest

from squeal.io import bom, weather
from squeal.studies import synthetic_station as ss

TZ = "Australia/Adelaide"


def es(t):
    return 6.1094 * math.exp(17.625 * t / (243.04 + t))


@pytest.fixture(scope="module")
def daily():
    # 2019-03-30 .. 2019-04-12 spans the end of daylight saving (7 April)
    dates = pd.date_range("2019-03-30", periods=14, freq="D")
    return pd.DataFrame({"date": dates, "rh_percent": np.linspace(40.0, 97.0, len(dates))})


@pytest.fixture(scope="module")
def station_file(tmp_path_factory, daily):
    path = tmp_path_factory.mktemp("station") / "HM01X_Data_099999_synthetic.txt"
    return ss.write_half_hourly_file(path, daily, TZ, seed=5)


def rows(path):
    lines = list(csv.reader(path.read_text().splitlines()))
    header = [h.strip() for h in lines[0]]
    return header, [[f.strip() for f in r] for r in lines[1:]]


def test_same_seed_same_bytes_other_seed_other_temperatures(tmp_path, daily, station_file):
    again = ss.write_half_hourly_file(tmp_path / "a.txt", daily, TZ, seed=5)
    other = ss.write_half_hourly_file(tmp_path / "b.txt", daily, TZ, seed=6)
    assert again.read_bytes() == station_file.read_bytes()
    assert other.read_bytes() != station_file.read_bytes()


def test_layout_is_the_bom_half_hourly_one(station_file):
    assert weather.detect_weather_format(station_file) == "bom-half-hourly"
    header, data = rows(station_file)
    assert tuple(header) == tuple(h.strip() for h in ss.HALF_HOURLY_HEADER)
    assert all(len(r) == len(header) and r[0] == "hm" and r[-1] == "#" for r in data)
    # every UTC half hour of 14 local days: 14 * 48 + 2 (the 25-hour day of 7 April)
    assert len(data) == 14 * 48 + 2
    # local standard time is local time less the hour of daylight saving, until 7 April 03:00
    first, last = data[0], data[-1]
    assert first[2:7] == ["2019", "03", "30", "00", "00"]
    assert first[7:12] == ["2019", "03", "29", "23", "00"]
    assert last[2:7] == last[7:12] == ["2019", "04", "12", "23", "30"]


def test_rh_is_the_magnus_rh_of_the_written_temperature_and_dew_point(station_file):
    header, data = rows(station_file)
    i_t, i_td, i_rh = (header.index(c) for c in (bom.AWS_AIR_TEMPERATURE,
                                                 bom.AWS_DEW_POINT, bom.AWS_RH))
    for r in data:
        t, td, rh = float(r[i_t]), float(r[i_td]), int(r[i_rh])
        assert td <= t
        assert abs(rh - 100.0 * es(td) / es(t)) <= 0.5 + 1e-9


def test_daily_means_of_the_reader_are_the_targets_and_rh_peaks_at_dawn(station_file, daily):
    read = bom.read_bom_half_hourly(station_file, tz=TZ)
    assert read.n_rows_read == 14 * 48 + 2 and read.n_rows_unused == 0
    assert list(read.days["date"]) == list(daily["date"])
    # the day's mean RH is the target to within the rounding of RH to whole percent
    assert np.abs(read.days["rh_percent"] - daily["rh_percent"]).max() < 0.6
    header, data = rows(station_file)
    i_t, i_rh = header.index(bom.AWS_AIR_TEMPERATURE), header.index(bom.AWS_RH)
    frame = pd.DataFrame({"hour": [int(r[5]) for r in data], "day": [r[4] for r in data],
                          "t": [float(r[i_t]) for r in data], "rh": [int(r[i_rh]) for r in data]})
    dry_days = frame[frame["day"].isin(["30", "31"])]  # RH 40-45 %: never saturated
    by_hour = dry_days.groupby("hour")[["t", "rh"]].mean()
    assert by_hour["t"].idxmax() in (14, 15, 16) and by_hour["rh"].idxmin() in (14, 15, 16)
    assert by_hour["rh"].idxmax() in (2, 3, 4)


def test_bad_daily_input_is_refused(daily):
    with pytest.raises(ValueError, match="consecutive"):
        ss.station_observations(daily.drop(index=3), TZ, 0)
    with pytest.raises(ValueError, match="between 0 and 100"):
        ss.station_observations(daily.assign(rh_percent=100.0), TZ, 0)
