"""Vendor exports read as they come: the FABRICATED Sydney and Perth exports of
``data/examples/make_vendor_example.py`` through their format files, and every day's counts
against an independent pandas recomputation from the files themselves."""

from __future__ import annotations

import csv
import importlib.util
import io
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from squeal import cli
from squeal.io import daytable
from squeal.io.formats import read_passes_format, read_weather_format
from squeal.io.inputs import ReadOptions

SCRIPT = Path(__file__).resolve().parents[2] / "data" / "examples" / "make_vendor_example.py"


def _generator():
    spec = importlib.util.spec_from_file_location("make_vendor_example", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    root = tmp_path_factory.mktemp("vendor")
    gen = _generator()
    gen.main([str(root / "sydney"), "--site", "sydney"])
    gen.main([str(root / "perth"), "--site", "perth"])
    return root


def _squeal(monkeypatch, capsys, *args):
    status = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return status, out, err


def _sydney_by_pandas(folder: Path) -> pd.DataFrame:
    files = sorted((folder / "passes").glob("*.csv"))
    p = pd.concat([pd.read_csv(f, dtype=str) for f in files], ignore_index=True)
    p["date"] = pd.to_datetime(p["Date"], format="%d/%m/%Y")
    p["squeal"] = p["Squeal"].eq("Yes")
    p["speed"] = p["Axle Speed (km/h)"].astype(float)
    counts = p.groupby("date").agg(n_passes=("squeal", "size"), n_squeal=("squeal", "sum"),
                                   mean_speed_kmh=("speed", "mean"))
    w = pd.read_csv(folder / "weather_hourly.csv")
    local = (pd.to_datetime(w["Date/Time"]).dt.tz_localize("+10:00")
             .dt.tz_convert("Australia/Sydney").dt.tz_localize(None))
    w = pd.DataFrame({"date": local.dt.normalize(), "quarter": local.dt.hour // 6,
                      "rh": w["RH (%)"].clip(upper=100.0)})
    daily = w.groupby("date").agg(rh_percent=("rh", "mean"), n_readings=("rh", "size"),
                                  quarters=("quarter", "nunique"))
    daily = daily[(daily["n_readings"] >= 4) & (daily["quarters"] == 4)]
    return counts.join(daily[["rh_percent", "n_readings"]], how="inner").reset_index()


def _perth_by_pandas(folder: Path) -> pd.DataFrame:
    p = pd.read_csv(folder / "passes.csv")
    p["date"] = pd.to_datetime(p["Timestamp (AWST)"]).dt.normalize()
    p["squeal"] = p["Max Level (dB)"] >= 90
    counts = p.groupby("date").agg(n_passes=("squeal", "size"), n_squeal=("squeal", "sum"),
                                   mean_speed_kmh=("Speed (km/h)", "mean"))
    rows = []
    for f in sorted((folder / "bom").glob("*.csv")):
        for r in csv.reader(io.StringIO(f.read_bytes().decode("cp1252"))):
            if len(r) > 5 and r[1][:4].isdigit() and r[4] and r[5]:
                rows.append((pd.Timestamp(r[1]), (float(r[4]) + float(r[5])) / 2))
    weather = pd.DataFrame(rows, columns=["date", "rh_percent"]).set_index("date")
    return counts.join(weather, how="inner").reset_index()


def _assert_same(written: str, expected: pd.DataFrame, columns):
    got = pd.read_csv(io.StringIO(written))
    got["date"] = pd.to_datetime(got["date"])
    assert got["date"].tolist() == expected["date"].tolist()
    for c in columns:
        assert np.allclose(got[c].to_numpy(float), expected[c].to_numpy(float), rtol=1e-5,
                           atol=0), c


def test_sydney_monthly_exports_are_read_as_they_come(exports, monkeypatch, capsys):
    folder = exports / "sydney"
    status, out, err = _squeal(
        monkeypatch, capsys, "days", "--passes", folder / "passes" / "*.csv",
        "--passes-format", folder / "passes_format.toml", "--weather",
        folder / "weather_hourly.csv", "--weather-format", folder / "weather_format.toml",
        "--tz", "Australia/Sydney")
    assert status == 0, err
    expected = _sydney_by_pandas(folder)
    _assert_same(out, expected, ["n_passes", "n_squeal", "mean_speed_kmh", "rh_percent",
                                 "n_readings"])
    # the day cut to three afternoon readings has no mean, and says so
    assert "2019-03-20" not in out and "without a daily mean" in err
    assert "days without weather: 2019-03-20" in err
    # the two trains at 02:36 on 7 April (the hour happens twice) are counted on that day
    table = daytable.load_days(
        sorted((folder / "passes").glob("*.csv")), folder / "weather_hourly.csv",
        tz="Australia/Sydney", reading=ReadOptions(
            passes_format=read_passes_format(folder / "passes_format.toml"),
            weather_format=read_weather_format(folder / "weather_format.toml")))
    assert table.n_passes_dst_resolved == 192
    assert table.n_passes_rejected == 0 and table.n_passes_repeated > 1000
    assert table.n_weather_clipped > 0 and table.accounting_holds()
    assert list(table.passes_files) == [str(p) for p in sorted((folder / "passes").glob("*"))]


def test_sydney_station_time_read_with_the_sites_zone_moves_days(exports, monkeypatch, capsys):
    # The standard-time station read as if it kept the site's clock: a different answer, which
    # is why the format file's tz (or --weather-tz) exists.
    folder = exports / "sydney"
    fmt = read_passes_format(folder / "passes_format.toml")
    wrong = daytable.load_days(folder / "passes", folder / "weather_hourly.csv",
                               tz="Australia/Sydney", reading=ReadOptions(
                                   passes_format=fmt, weather_format=read_weather_format(
                                       folder / "weather_format.toml").__class__(
                                       timestamp=("Date/Time",),
                                       timestamp_format="%Y-%m-%d %H:%M",
                                       rh_percent="RH (%)")))
    right = _sydney_by_pandas(folder)
    moved = wrong.days.set_index("date")["rh_percent"].reindex(right["date"]).to_numpy()
    assert np.nanmax(np.abs(moved - right["rh_percent"].to_numpy())) > 0.1


def test_perth_export_with_a_level_threshold_and_bom_files(exports, monkeypatch, capsys):
    folder = exports / "perth"
    bom = sorted((folder / "bom").glob("*.csv"))
    status, out, err = _squeal(
        monkeypatch, capsys, "days", "--passes", folder / "passes.csv", "--passes-format",
        folder / "passes_format.toml", "--weather", *bom, "--tz", "Australia/Perth")
    assert status == 0, err
    _assert_same(out, _perth_by_pandas(folder), ["n_passes", "n_squeal", "mean_speed_kmh",
                                                 "rh_percent"])
    # the monthly files as data/README.md names them: a pattern, as --passes takes one
    assert _squeal(monkeypatch, capsys, "days", "--passes", folder / "passes.csv",
                   "--passes-format", folder / "passes_format.toml", "--weather",
                   folder / "bom" / "*.csv", "--tz", "Australia/Perth") == (status, out, err)
    status, out, err = _squeal(
        monkeypatch, capsys, "fit", "--passes", folder / "passes.csv", "--passes-format",
        folder / "passes_format.toml", "--weather", *bom, "--tz", "Australia/Perth", "--json")
    assert status == 0, err
    fit = json.loads(out)
    assert fit["n_passes_read"] == len(pd.read_csv(folder / "passes.csv"))
    assert fit["passes_files"] == {str(folder / "passes.csv"): fit["n_passes_read"]}
