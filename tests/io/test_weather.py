"""BoM weather readers (on fixtures in BoM's layouts) and the synthetic RH climate."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from squeal.errors import InputError
from squeal.io import bom, weather
from squeal.studies import synthetic

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
sys.path.insert(0, str(FIXTURES))
import make_fixtures  # noqa: E402

ADELAIDE = "Australia/Adelaide"


def as_dict(days: pd.DataFrame) -> dict[str, float]:
    return {f"{d:%Y-%m-%d}": float(r) for d, r in zip(days["date"], days["rh_percent"],
                                                        strict=True)}


def test_fixtures_are_up_to_date(tmp_path, monkeypatch):
    monkeypatch.setattr(make_fixtures, "HERE", tmp_path)
    make_fixtures.main()
    for name in ("bom_dwo_201907.csv", "bom_dwo_201907_201908.csv",
                 "bom_hm01x_half_hourly.txt"):
        assert (tmp_path / name).read_bytes() == (FIXTURES / name).read_bytes(), name


def test_daily_observations_fixture_is_cp1252_with_preamble():
    raw = (FIXTURES / "bom_dwo_201907.csv").read_bytes()
    assert b"\xb0C" in raw  # the degree sign, as cp1252
    with pytest.raises(UnicodeDecodeError):
        raw.decode("utf-8")
    assert raw.startswith(b'"Daily Weather Observations for')


def test_daily_observations_are_the_mean_of_9am_and_3pm():
    read = bom.read_bom_daily_observations(FIXTURES / "bom_dwo_201907.csv")
    assert read.source_format == "bom-daily-observations"
    # 4 July has no 3 pm reading: no daily mean; 6 July's 101 % at 9 am is read as 100 %
    assert as_dict(read.days) == {"2019-07-01": 86.5, "2019-07-02": 79.0, "2019-07-03": 93.5,
                                  "2019-07-05": 75.0, "2019-07-06": 92.5}
    assert read.n_rows_read == 6 and read.n_rows_unused == 1


def test_concatenated_months_and_detection():
    path = FIXTURES / "bom_dwo_201907_201908.csv"
    assert weather.detect_weather_format(path) == "bom-daily-observations"
    read = weather.read_weather(path)
    assert len(read.days) == 7
    assert as_dict(read.days)["2019-08-02"] == 84.5


def test_half_hourly_fixture_drops_flagged_rows_and_groups_local_days():
    path = FIXTURES / "bom_hm01x_half_hourly.txt"
    assert weather.detect_weather_format(path) == "bom-half-hourly"
    read = weather.read_weather(path, tz=ADELAIDE)
    assert read.source_format == "bom-half-hourly"
    expected = make_fixtures.expected_aws_daily_means()
    assert as_dict(read.days) == pytest.approx(expected)
    # 2019-04-07 is 25 h long (daylight saving ends): 50 half-hourly rows
    assert read.n_rows_read == 48 + 50
    assert read.n_rows_unused == 4  # W, S, I and one empty reading


def test_half_hourly_standard_time_only_uses_the_zone(tmp_path):
    lines = (FIXTURES / "bom_hm01x_half_hourly.txt").read_text().splitlines()
    header = lines[0].split(",")
    keep = [i for i in range(len(header)) if not 2 <= i <= 6]  # drop the 'Local time' group
    text = "\n".join(",".join(line.split(",")[i] for i in keep) for line in lines) + "\n"
    path = tmp_path / "std_only.txt"
    path.write_text(text)
    with_zone = bom.read_bom_half_hourly(path, tz=ADELAIDE)
    assert as_dict(with_zone.days) == pytest.approx(make_fixtures.expected_aws_daily_means())
    without = bom.read_bom_half_hourly(path, min_readings=1)
    assert len(without.days) == 3  # standard-time days: the first hour falls on 5 April
    assert without.days["n_readings"].iloc[0] == 2  # too few for a mean by default:
    assert bom.read_bom_half_hourly(path).n_days_too_few == 1


def test_bom_rh_far_above_100_is_an_error(tmp_path):
    text = (FIXTURES / "bom_hm01x_half_hourly.txt").read_text().replace(" 80,N,", "180,N,", 1)
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError, match="within 0-100") as err:
        weather.read_weather(path)
    assert err.value.line == 2


def test_daily_observations_bad_reading_is_located(tmp_path):
    raw = (FIXTURES / "bom_dwo_201907.csv").read_bytes().replace(b",88,", b",wet,", 1)
    path = tmp_path / "bad.csv"
    path.write_bytes(raw)
    with pytest.raises(InputError, match="not a number") as err:
        bom.read_bom_daily_observations(path)
    assert err.value.line == 8 and err.value.column == bom.DWO_RH_9AM


def test_daily_observations_lenient_sets_bad_rows_aside(tmp_path):
    raw = (FIXTURES / "bom_dwo_201907.csv").read_bytes().replace(b",88,", b",wet,", 1)
    path = tmp_path / "bad.csv"
    path.write_bytes(raw)
    read = weather.read_weather(path, lenient=True)
    assert "2019-07-02" not in as_dict(read.days) and "2019-07-01" in as_dict(read.days)
    assert read.rejects[["line", "column"]].values.tolist() == [[8, bom.DWO_RH_9AM]]
    assert "not a number: 'wet'" in read.rejects["reason"].iloc[0]


def test_half_hourly_lenient_sets_bad_rows_aside(tmp_path):
    text = (FIXTURES / "bom_hm01x_half_hourly.txt").read_text()
    text = text.replace(" 80,N,", "180,N,", 1).replace(" 81,N,", " xx,N,", 1)
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError, match="within 0-100") as err:
        weather.read_weather(path)
    assert err.value.line == 2
    read = weather.read_weather(path, lenient=True)
    assert read.rejects["line"].tolist() == [2, 3]
    assert read.rejects["reason"].str.contains("within 0-100|not a number").all()
    good = weather.read_weather(FIXTURES / "bom_hm01x_half_hourly.txt")
    assert read.n_rows_read == good.n_rows_read and len(read.days) == len(good.days)


def test_several_weather_files_are_combined(tmp_path):
    extra = tmp_path / "extra.csv"
    extra.write_text("date,rh_percent\n2019-07-04,90\n")
    read = weather.read_weather([FIXTURES / "bom_dwo_201907.csv", extra])
    assert as_dict(read.days)["2019-07-04"] == 90.0
    clash = tmp_path / "clash.csv"
    clash.write_text("date,rh_percent\n2019-07-01,50\n")
    with pytest.raises(Exception, match="disagree about 2019-07-01"):
        weather.read_weather([FIXTURES / "bom_dwo_201907.csv", clash])


def _hourly(path, hours, start="2019-02-27T00:00:00Z", zone_text="Z"):
    """Hourly readings in UTC, RH 50 + the hour of day; ``hours`` picks which of them."""
    t0 = pd.Timestamp(start)
    rows = [f"{(t0 + pd.Timedelta(hours=h)):%Y-%m-%dT%H:%M:%S}{zone_text},{50 + h % 24}\n"
            for h in hours]
    path.write_text("timestamp,rh_percent\n" + "".join(rows))
    return path


def test_a_local_day_split_over_two_files_keeps_all_its_readings(tmp_path):
    # Monthly files cut at midnight UTC: local day 2019-03-01 in +10:00 has 10 readings in the
    # February file and 14 in the March one; read together they are the one file's 24.
    hours = range(4 * 24)
    split = pd.Timestamp("2019-03-01T00:00:00Z") - pd.Timestamp("2019-02-27T00:00:00Z")
    cut = int(split / pd.Timedelta(hours=1))
    whole = weather.read_weather(_hourly(tmp_path / "all.csv", hours), tz="+10:00")
    parts = [_hourly(tmp_path / "feb.csv", hours[:cut]),
             _hourly(tmp_path / "mar.csv", hours[cut:])]
    read = weather.read_weather(parts, tz="+10:00")
    pd.testing.assert_frame_equal(read.days, whole.days)
    assert "2019-03-01" in as_dict(read.days) and read.n_days_too_few == whole.n_days_too_few
    assert read.notes == whole.notes
    low = weather.read_weather(parts, tz="+10:00", min_readings=1)  # was "files disagree"
    assert as_dict(low.days)["2019-03-01"] == as_dict(whole.days)["2019-03-01"]


def test_readings_repeated_in_another_file_follow_the_one_rule(tmp_path):
    day = range(24, 48)
    first = _hourly(tmp_path / "a.csv", day)
    again = _hourly(tmp_path / "b.csv", day[5:7])  # the same two readings: merged
    read = weather.read_weather([first, again], tz="UTC")
    assert read.n_repeats_merged == 2
    assert read.days["n_readings"].tolist() == weather.read_weather(
        first, tz="UTC").days["n_readings"].tolist()
    other = tmp_path / "c.csv"
    other.write_text("timestamp,rh_percent\n2019-02-28T05:00:00Z,10\n")
    with pytest.raises(InputError, match=r"different rh_percent \(55 on .*a.csv line 7, 10 "
                                         r"here\)") as err:
        weather.read_weather([first, other], tz="UTC")
    assert err.value.line == 2 and Path(err.value.path).name == "c.csv"
    lenient = weather.read_weather([first, other], tz="UTC", lenient=True)
    assert sorted(Path(f).name for f in lenient.rejects["file"]) == ["a.csv", "c.csv"]
    assert lenient.days["n_readings"].tolist() == [23]


# ------------------------------------------------------------------------------- climate

def test_seasonal_cycle_peaks_in_winter():
    dates = pd.date_range("2019-01-01", "2019-12-31", freq="D")
    seasonal = synthetic.seasonal_mean_rh_percent(dates)
    climate = synthetic.HumidityClimate()
    assert dates[np.argmax(seasonal)].month == 7
    assert dates[np.argmin(seasonal)].month == 1
    assert seasonal.max() - seasonal.min() == pytest.approx(
        2 * climate.seasonal_amplitude_rh_percent, abs=0.01)


def test_daily_rh_is_bounded_and_persistent():
    rng = np.random.default_rng(11)
    dates = pd.date_range("2017-01-01", periods=3 * 365, freq="D")
    rh = synthetic.daily_mean_rh_percent(rng, dates)
    assert (rh > 0).all() and (rh < 100).all()
    anomaly = rh - synthetic.seasonal_mean_rh_percent(dates)
    lag1 = np.corrcoef(anomaly[:-1], anomaly[1:])[0, 1]
    assert 0.55 < lag1 < 0.8  # the AR(1) persistence (0.7 on the logit scale)
    assert abs(rh.mean() - synthetic.HumidityClimate().annual_mean_rh_percent) < 4


def test_ar1_series_has_the_asked_moments():
    x = synthetic.ar1_series(np.random.default_rng(5), 200_000, 0.6, 2.0)
    assert x.std() == pytest.approx(2.0, rel=0.02)
    assert np.corrcoef(x[:-1], x[1:])[0, 1] == pytest.approx(0.6, abs=0.01)


def test_half_hourly_cycle_averages_to_the_daily_mean():
    daily = pd.DataFrame({"date": pd.date_range("2019-06-01", periods=5, freq="D"),
                          "rh_percent": [50.0, 96.0, 3.0, 70.0, 100.0]})
    half = synthetic.half_hourly_rh_percent(daily, ADELAIDE)
    assert len(half) == 5 * 48
    assert half["rh_percent"].between(0, 100).all()
    local_day = half["timestamp"].dt.tz_localize(None).dt.normalize()
    means = half.groupby(local_day)["rh_percent"].mean().to_numpy()
    assert means == pytest.approx(daily["rh_percent"].to_numpy())
    at = half.set_index(half["timestamp"].dt.strftime("%Y-%m-%d %H:%M"))["rh_percent"]
    assert at["2019-06-01 15:00"] < 50 < at["2019-06-01 03:00"]  # dry afternoon, moist dawn
