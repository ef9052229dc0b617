"""``squeal days --rh-at rail``: the day's mean RH at the rail surface from a BoM half-hourly file,
recomputed independently (csv module and math only), its accounting and its errors."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from cli_runner import squeal

from squeal.io import bom
from squeal.physics.railtemperature import RailTemperatureAssumption

constant_rail = RailTemperatureAssumption.constant

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "bom_hm01x_half_hourly.txt"
T_COLUMN, RH_COLUMN = "Air Temperature in degrees C", "Relative humidity in percentage %"
DEW_COLUMN = "Dew point temperature in degrees C"


def es(t):
    return 6.1094 * math.exp(17.625 * t / (243.04 + t))


def varied_fixture(tmp_path, edit=None) -> Path:
    """The fixture with the air temperature varying over the day (8 to 22 degC)."""
    lines = FIXTURE.read_text().splitlines()
    header = next(csv.reader([lines[0]]))
    i_t = header.index(T_COLUMN)
    out = [lines[0]]
    for k, line in enumerate(lines[1:]):
        fields = next(csv.reader([line]))
        fields[i_t] = f"{15 + 7 * math.sin(2 * math.pi * k / 48):5.1f}"
        if edit:
            edit(k, fields, header)
        out.append(",".join(fields))
    path = tmp_path / "HM01X_Data_099999.txt"
    path.write_text("\n".join(out) + "\n")
    return path


def expected_daily_rail_rh(path: Path, offset: float) -> dict:
    """Daily mean of min(100, RH e_s(T) / e_s(T + offset)) over usable observations."""
    rows = list(csv.reader(path.read_text().splitlines()))
    header = [h.strip() for h in rows[0]]
    i_t, i_rh = header.index(T_COLUMN), header.index(RH_COLUMN)
    i_q, i_tq = i_rh + 1, i_t + 1
    by_day: dict = {}
    for r in rows[1:]:
        r = [f.strip() for f in r]
        flagged = r[i_q] in ("W", "S", "I") or r[i_tq] in ("W", "S", "I")
        if r[i_rh] == "" or r[i_t] == "" or flagged:
            continue
        rh = min(float(r[i_rh]), 100.0)
        t = float(r[i_t])
        rail = min(100.0, rh * es(t) / es(t + offset))
        day = f"{r[2]}-{r[3]}-{r[4]}"
        by_day.setdefault(day, []).append(rail)
    return {d: sum(v) / len(v) for d, v in by_day.items()}


@pytest.fixture()
def passes(tmp_path) -> Path:
    path = tmp_path / "passes.csv"
    stamps = ["2019-04-06T08:00:00+10:30", "2019-04-06T16:00:00+10:30",
              "2019-04-07T09:00:00+09:30", "2019-04-07T17:00:00+09:30"]
    path.write_text("timestamp,speed_kmh,squeal\n" + "".join(
        f"{s},{20 + i},{i % 2}\n" for i, s in enumerate(stamps)))
    return path


@pytest.mark.parametrize("offset", [10.0, -3.0, 0.0])
def test_rail_rh_matches_an_independent_recomputation(tmp_path, passes, offset):
    weather_path = varied_fixture(tmp_path)
    out = tmp_path / "days.csv"
    status, _, err = squeal("days", "--passes", passes, "--weather", weather_path,
                            "--tz", "Australia/Adelaide", "--rh-at", "rail",
                            "--rail-offset-c", offset, "--out", out)
    assert status == 0, err
    days = pd.read_csv(out)
    expected = expected_daily_rail_rh(weather_path, offset)
    assert list(days["date"]) == sorted(expected)
    for d, rh in zip(days["date"], days["rh_percent"], strict=True):
        assert rh == pytest.approx(expected[d], rel=1e-5)  # the table is written to 6 digits
    assert f"rail = air {offset:+g} degC, an assumption" in err
    assert "at or below the dew point" in err


def test_rail_at_air_temperature_is_the_air_rh(tmp_path, passes):
    path = varied_fixture(tmp_path)
    air = bom.read_bom_half_hourly(path, tz="Australia/Adelaide").days
    rail = bom.read_bom_half_hourly(path, tz="Australia/Adelaide",
                                        rail_temperature=constant_rail(0.0)).days
    pd.testing.assert_frame_equal(air, rail, check_exact=False, rtol=1e-12)


def test_a_warm_rail_is_drier_and_a_cold_one_condenses(tmp_path):
    path = varied_fixture(tmp_path)
    air = bom.read_bom_half_hourly(path, tz="Australia/Adelaide")
    warm = bom.read_bom_half_hourly(path, tz="Australia/Adelaide",
                                        rail_temperature=constant_rail(10.0))
    cold = bom.read_bom_half_hourly(path, tz="Australia/Adelaide",
                                        rail_temperature=constant_rail(-8.0))
    assert (warm.days["rh_percent"] < air.days["rh_percent"]).all()
    assert (cold.days["rh_percent"] > air.days["rh_percent"]).all()
    def condensing(read):
        return int(re.search(r": ([\d,]+) of [\d,]+ observations", read.notes[1]).group(1))
    assert condensing(warm) == 0 and condensing(cold) > 0
    assert warm.source_format == "bom-half-hourly, RH at the rail surface"


def test_observations_without_temperature_are_unused_and_bad_ones_located(tmp_path, passes):
    def blank(k, fields, header):
        if k == 3:
            fields[header.index(T_COLUMN)] = "   "
        if k == 4:
            fields[header.index(T_COLUMN) + 1] = "W"
    path = varied_fixture(tmp_path, blank)
    air = bom.read_bom_half_hourly(path, tz="Australia/Adelaide")
    rail = bom.read_bom_half_hourly(path, tz="Australia/Adelaide",
                                        rail_temperature=constant_rail(5.0))
    assert rail.n_rows_read == air.n_rows_read
    assert rail.n_rows_unused == air.n_rows_unused + 2

    def hot(k, fields, header):
        if k == 20:
            fields[header.index(T_COLUMN)] = " 45.0"
    path = varied_fixture(tmp_path, hot)
    status, _, err = squeal("days", "--passes", passes, "--weather", path, "--rh-at", "rail",
                            "--rail-offset-c", "10", "--tz", "Australia/Adelaide")
    assert status == 2 and "HM01X_Data_099999.txt:22:" in err and "Magnus" in err
    rejects = tmp_path / "rejects.csv"
    status, _, err = squeal("days", "--passes", passes, "--weather", path, "--rh-at", "rail",
                            "--rail-offset-c", "10", "--tz", "Australia/Adelaide",
                            "--lenient", "--rejects", rejects)
    assert status == 0, err
    assert "Magnus" in rejects.read_text()


@pytest.mark.parametrize("args, message", [
    (("--rh-at", "rail"), "needs --rail-offset-c"),
    (("--rail-offset-c", "5"), "needs --rh-at rail"),
    (("--rh-at", "rail", "--rail-offset-c", "80"), "within -30 to 40"),
])
def test_option_errors(tmp_path, passes, args, message):
    status, stdout, err = squeal("days", "--passes", passes, "--weather", FIXTURE, *args)
    assert status == 2 and stdout == "" and err.count("\n") == 1 and message in err


def test_other_weather_formats_are_refused(tmp_path, passes):
    daily = tmp_path / "weather.csv"
    daily.write_text("date,rh_percent\n2019-04-06,60\n2019-04-07,70\n")
    status, _, err = squeal("days", "--passes", passes, "--weather", daily, "--rh-at", "rail",
                            "--rail-offset-c", "5")
    assert status == 2 and err.count("\n") == 1 and "needs BoM half-hourly files" in err


# --------------------------------------------------------------------------------------------
# A rail temperature that follows the sun, on the SYNTHETIC station file, as a subprocess
# --------------------------------------------------------------------------------------------

def sun_offset(hour, excess, deficit, rise=6.0, set_=18.0):
    """rail - air of squeal.physics.railtemperature, written out again with math only."""
    if rise < hour < set_:
        return -deficit + (excess + deficit) * math.sin(math.pi * (hour - rise) / (set_ - rise))
    return -deficit


def test_sun_following_offset_matches_the_formula():
    from squeal.physics import railtemperature as rt

    a = rt.RailTemperatureAssumption(15.0, 2.0)
    hours = [0.0, 5.5, 6.0, 6.5, 9.0, 12.0, 17.5, 18.0, 23.5]
    got = rt.rail_minus_air_c(hours, a)
    assert list(got) == pytest.approx([sun_offset(h, 15.0, 2.0) for h in hours], abs=1e-12)
    assert got.max() == pytest.approx(15.0) and got.min() == pytest.approx(-2.0)
    c = rt.RailTemperatureAssumption.constant(4.0)
    assert c.is_constant and np.allclose(rt.rail_minus_air_c(hours, c), 4.0)
    with pytest.raises(ValueError):
        rt.RailTemperatureAssumption(5.0, 1.0, sunrise_hour=19.0, sunset_hour=7.0)


@pytest.fixture()
def synthetic_site(tmp_path):
    """Ten synthetic days of station file and hand-written passes (4 a day)."""
    from squeal.studies import synthetic_station

    dates = pd.date_range("2019-03-30", periods=10, freq="D")
    daily = pd.DataFrame({"date": dates, "rh_percent": np.linspace(55.0, 95.0, len(dates))})
    station = synthetic_station.write_half_hourly_file(
        tmp_path / "HM01X_Data_099999_synthetic.txt", daily, "Australia/Adelaide", seed=1)
    lines = ["timestamp,speed_kmh,squeal"]
    for d in dates:
        for h in (3, 9, 15, 21):
            stamp = (d + pd.Timedelta(hours=h)).tz_localize("Australia/Adelaide")
            lines.append(f"{stamp.isoformat()},{20 + h},{int(h == 3)}")
    passes_path = tmp_path / "passes.csv"
    passes_path.write_text("\n".join(lines) + "\n")
    return passes_path, station


def expected_sun_rail_rh(path: Path, excess: float, deficit: float):
    """Daily mean rail RH and the condensing count, from the file with csv and math only."""
    rows = list(csv.reader(path.read_text().splitlines()))
    header = [h.strip() for h in rows[0]]
    i_t, i_rh = header.index(T_COLUMN), header.index(RH_COLUMN)
    by_day, condensing, n = {}, 0, 0
    for r in rows[1:]:
        r = [f.strip() for f in r]
        hour = int(r[5]) + int(r[6]) / 60.0  # the local-time columns
        t, rh = float(r[i_t]), min(float(r[i_rh]), 100.0)
        rail = rh * es(t) / es(t + sun_offset(hour, excess, deficit))
        condensing += rail >= 100.0
        n += 1
        by_day.setdefault(f"{r[2]}-{r[3]}-{r[4]}", []).append(min(rail, 100.0))
    return {d: sum(v) / len(v) for d, v in by_day.items()}, condensing, n


def test_squeal_days_rh_at_rail_on_the_synthetic_station_as_a_subprocess(tmp_path,
                                                                        synthetic_site):
    import subprocess
    import sys

    passes_path, station = synthetic_site
    before = station.read_bytes(), passes_path.read_bytes()
    out = tmp_path / "days.csv"
    run = subprocess.run(
        [sys.executable, "-m", "squeal", "days", "--passes", str(passes_path), "--weather",
         str(station), "--tz", "Australia/Adelaide", "--rh-at", "rail",
         "--rail-day-excess-c", "15", "--rail-night-deficit-c", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert (station.read_bytes(), passes_path.read_bytes()) == before
    expected, condensing, n = expected_sun_rail_rh(station, 15.0, 2.0)
    days = pd.read_csv(out)
    assert list(days["date"]) == sorted(expected)
    for d, rh in zip(days["date"], days["rh_percent"], strict=True):
        assert rh == pytest.approx(expected[d], rel=1e-5)
    assert list(days["n_passes"]) == [4] * 10 and list(days["n_squeal"]) == [1] * 10
    # its own accounting: every row read is used, and the condensing count is the file's
    err = run.stderr
    assert "Traceback" not in err
    assert re.search(rf"weather rows read\s+{n}\n", err)
    assert re.search(r"  without a reading\s+0\n", err)
    assert "rail = air +15 degC at midday, -2 degC at night (sun 06-18 h), an assumption" in err
    assert f"{condensing:,d} of {n:,d} observations with the rail at or below the dew point" in err
    assert 0 < condensing < n
    # the air's RH (no --rh-at rail): on these days the sun-warmed rail is drier on the day's mean
    air = tmp_path / "air.csv"
    run_air = subprocess.run(
        [sys.executable, "-m", "squeal", "days", "--passes", str(passes_path), "--weather",
         str(station), "--tz", "Australia/Adelaide", "--out", str(air)],
        capture_output=True, text=True, timeout=120)
    assert run_air.returncode == 0, run_air.stderr
    assert (pd.read_csv(air)["rh_percent"] > days["rh_percent"]).all()


@pytest.mark.parametrize("args, message", [
    (("--rh-at", "rail", "--rail-day-excess-c", "15"), "needs --rail-offset-c"),
    (("--rh-at", "rail", "--rail-offset-c", "5", "--rail-day-excess-c", "15",
      "--rail-night-deficit-c", "2"), "not both"),
    (("--rail-day-excess-c", "15", "--rail-night-deficit-c", "2"), "needs --rh-at rail"),
    (("--rh-at", "rail", "--rail-day-excess-c", "15", "--rail-night-deficit-c", "2",
      "--rail-sun-hours", "19", "7"), "RISE < SET"),
    (("--rh-at", "rail", "--rail-day-excess-c", "55", "--rail-night-deficit-c", "2"),
     "within -30 to 40"),
])
def test_sun_option_errors(passes, args, message):
    status, stdout, err = squeal("days", "--passes", passes, "--weather", FIXTURE, *args)
    assert status == 2 and stdout == "" and err.count("\n") == 1 and message in err


def test_rail_humidity_study_is_the_readers_daily_means_through_the_fit(synthetic_site):
    from squeal.analysis import railhumidity
    from squeal.physics import railtemperature
    from squeal.stats import fitting

    _, station = synthetic_site
    assumption = railtemperature.RailTemperatureAssumption(15.0, 2.0)
    from types import SimpleNamespace

    fit = SimpleNamespace(probability=lambda rh: fitting.squeal_probability_fitted(
        rh, 1.19, -1.20, 1.84, 0.60, -0.0022))  # only probability() is used
    study = railhumidity.rail_humidity_study(station, "Australia/Adelaide", assumption, fit)
    expected, condensing, n = expected_sun_rail_rh(station, 15.0, 2.0)
    assert study.n_observations == n
    assert study.condensing_share == pytest.approx(condensing / n)
    got = dict(zip(study.days["date"].dt.strftime("%Y-%m-%d"), study.days["rail_rh_percent"],
                   strict=True))
    assert got == pytest.approx(expected, rel=1e-12)
    p = [0.5 * (1 + math.erf(1.19 - 1.20 * (0.60 - 0.0022 * h) - 1.84))
         for h in study.days["rail_rh_percent"]]
    assert list(study.days["p_rail"]) == pytest.approx(p, rel=1e-9)
    assert (study.days["p_rail"] < study.days["p_air"]).all()  # drier rail, less squeal
    text = str(study)
    assert "rail = air +15 degC at midday" in text and "observations used" in text


@pytest.mark.parametrize("column, k, value, flag_next", [
    (T_COLUMN, 10, " abc", False),       # a bad air temperature
    (DEW_COLUMN, 12, " x.1", True),      # a bad dew point, the next row's dew point flagged
])
def test_a_temperature_that_is_not_a_number_is_located(tmp_path, passes, column, k, value,
                                                       flag_next):
    def bad(row, fields, header):
        if row == k:
            fields[header.index(column)] = value
        if flag_next and row == k + 1:
            fields[header.index(column) + 1] = "S"
    path = varied_fixture(tmp_path, bad)
    status, stdout, err = squeal("days", "--passes", passes, "--weather", path, "--rh-at",
                                 "rail", "--rail-offset-c", "5", "--tz", "Australia/Adelaide")
    assert status == 2 and stdout == "" and err.count("\n") == 1
    # row k of the data is physical line k + 2 (the header is line 1)
    assert f"HM01X_Data_099999.txt:{k + 2}:" in err and column in err and "not a number" in err


def test_a_flagged_dew_point_is_not_shown(tmp_path):
    def flagged(k, fields, header):
        if k == 13:
            fields[header.index(DEW_COLUMN) + 1] = "S"
    path = varied_fixture(tmp_path, flagged)
    read = bom.read_bom_half_hourly(path, tz="Australia/Adelaide",
                                        rail_temperature=constant_rail(5.0))
    obs = read.observations
    assert obs["dew_point_c"].isna().sum() == 1  # the suspect dew point is not passed on
    assert len(obs) == read.n_rows_read - read.n_rows_unused  # every used row, one each
