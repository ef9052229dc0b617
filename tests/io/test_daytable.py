"""Reading, validating and aggregating passes and weather (squeal.io.passes, .weather,
.daytable)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from squeal import cli
from squeal.errors import InputError, SquealError
from squeal.io import daytable
from squeal.io.formats import PassesFormat
from squeal.io.inputs import ReadOptions
from squeal.io.passes import read_passes
from squeal.io.timestamps import local_day_from_instant

ADELAIDE = "Australia/Adelaide"
SQUEAL = Path(sys.executable).with_name("squeal")

PASSES = """timestamp,speed_kmh,squeal,level_db,vehicle_id
2019-01-01T06:00:00+10:30,30.0,0,,W1
2019-01-01T06:00:01+10:30,10.0,1,95.5,W1
2019-01-01T18:30:00+10:30,50.0,false,,W2
2019-01-02T07:00:00+10:30,20.0,TRUE,92.0,W3
2019-01-02T07:00:01+10:30,40.0,0,,W3
2019-01-03T07:00:00+10:30,35.0,1,91.0,W4
"""
WEATHER = "date,rh_percent\n2019-01-01,40.0\n2019-01-02,55.5\n2019-01-03,70\n"


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, str):
        text = text.encode("utf-8")
    path.write_bytes(text)
    return path


@pytest.fixture
def good(tmp_path):
    return write(tmp_path, "passes.csv", PASSES), write(tmp_path, "weather.csv", WEATHER)


def run_cli(*args: str, capsys) -> tuple[int, str, str]:
    status = cli.main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


# ---------------------------------------------------------------------------------- good input

def test_days_are_counted_and_joined(good):
    table = daytable.load_days(*good)
    days = table.days
    assert list(days.columns) == ["date", "n_passes", "n_squeal", "rh_percent", "mean_speed_kmh"]
    assert [f"{d:%Y-%m-%d}" for d in days["date"]] == ["2019-01-01", "2019-01-02", "2019-01-03"]
    assert days["n_passes"].tolist() == [3, 2, 1]
    assert days["n_squeal"].tolist() == [1, 1, 1]
    assert days["rh_percent"].tolist() == [40.0, 55.5, 70.0]
    assert days["mean_speed_kmh"].tolist() == pytest.approx([30.0, 30.0, 35.0])
    speeds = np.array([30, 10, 50, 20, 40, 35.0])
    assert table.mean_speed_kmh == pytest.approx(speeds.mean())
    assert table.sd_speed_kmh == pytest.approx(speeds.std(ddof=1))
    assert table.n_passes_read == 6 and table.n_passes_used == 6
    assert table.accounting_holds()
    assert days["date"].dtype == "datetime64[ns]"


def test_parquet_gives_the_same_table_as_csv(good, tmp_path):
    frame = pd.read_csv(good[0])
    frame["timestamp"] = pd.to_datetime(frame["timestamp"]).dt.tz_convert(ADELAIDE)
    frame["squeal"] = frame["squeal"].astype(str).str.lower().isin(["1", "true"])
    path = tmp_path / "passes.parquet"
    frame.to_parquet(path)
    from_csv = daytable.load_days(good[0], good[1], tz=ADELAIDE)
    from_parquet = daytable.load_days(path, good[1], tz=ADELAIDE)
    pd.testing.assert_frame_equal(from_csv.days, from_parquet.days)


def test_parquet_with_text_columns_is_accepted(good, tmp_path):
    frame = pd.read_csv(good[0], dtype=str, keep_default_na=False)
    path = tmp_path / "passes.parquet"
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), path)
    assert daytable.load_days(path, good[1]).days["n_passes"].tolist() == [3, 2, 1]


def test_local_day_follows_the_time_zone(tmp_path):
    # 13:45 UTC on 1 January is 00:15 on 2 January in Adelaide (UTC+10:30 in summer)
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-01-01T13:45:00Z,30,1\n")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-01-01,50\n2019-01-02,60\n")
    local = daytable.load_days(passes, weather, tz=ADELAIDE).days
    written = daytable.load_days(passes, weather).days
    assert f"{local['date'].iloc[0]:%Y-%m-%d}" == "2019-01-02"
    assert f"{written['date'].iloc[0]:%Y-%m-%d}" == "2019-01-01"


def test_naive_local_times_need_and_use_the_zone(tmp_path):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-07-01 23:59:59,30,0\n"
                   "2019-07-02 00:00:00,30,1\n")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-07-01,80\n2019-07-02,85\n")
    days = daytable.load_days(passes, weather, tz=ADELAIDE).days
    assert days["n_passes"].tolist() == [1, 1]
    with pytest.raises(InputError, match="no UTC offset") as err:
        daytable.load_days(passes, weather)
    assert err.value.line == 2 and err.value.column == "timestamp"


def test_dst_days_are_23_and_25_hours_long(tmp_path):
    # Adelaide: clocks back 03:00 -> 02:00 on 2019-04-07, forward 02:00 -> 03:00 on 2019-10-06
    rows = ["timestamp,speed_kmh,squeal"]
    for day, offsets in (("2019-04-07", ("+10:30", "+09:30")),
                         ("2019-10-06", ("+09:30", "+10:30"))):
        rows.append(f"{day}T00:10:00{offsets[0]},30,0")
        rows.append(f"{day}T23:50:00{offsets[1]},30,0")
    passes = write(tmp_path, "p.csv", "\n".join(rows) + "\n")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-04-07,70\n2019-10-06,75\n")
    days = daytable.load_days(passes, weather, tz=ADELAIDE).days
    assert days["n_passes"].tolist() == [2, 2]


def test_extra_columns_are_kept(good):
    frame = read_passes(good[0], tz=ADELAIDE)
    assert {"vehicle_id", "level_db", "local_date"} <= set(frame.columns)
    assert frame["vehicle_id"].tolist() == ["W1", "W1", "W2", "W3", "W3", "W4"]
    assert frame["squeal"].dtype == bool


def test_bom_and_crlf_are_accepted(tmp_path, good):
    text = "\ufeff" + PASSES.replace("\n", "\r\n")
    passes = write(tmp_path, "bom.csv", text)
    weather = write(tmp_path, "wbom.csv", "\ufeff" + WEATHER.replace("\n", "\r\n"))
    days = daytable.load_days(passes, weather).days
    assert days["n_passes"].tolist() == [3, 2, 1]


def test_sub_daily_weather_is_averaged_per_local_day(tmp_path, good):
    weather = write(tmp_path, "w.csv", "timestamp,rh_percent\n"
                    "2019-01-01T09:00:00+10:30,30\n2019-01-01T15:00:00+10:30,50\n"
                    "2019-01-02T09:00:00+10:30,60\n2019-01-03T09:00:00+10:30,70\n")
    table = daytable.load_days(good[0], weather, tz=ADELAIDE,
                               reading=ReadOptions(min_readings=1))
    assert table.days["rh_percent"].tolist() == [40.0, 60.0, 70.0]
    assert table.days["n_readings"].tolist() == [2, 1, 1]
    assert table.weather_format == "sub-daily"
    # by default a day's readings must be 4 or more, one in each quarter of the day
    short = daytable.load_days(good[0], weather, tz=ADELAIDE)
    assert len(short.days) == 0 and short.n_weather_days_too_few == 3


def test_identical_duplicate_weather_dates_are_merged(tmp_path, good):
    weather = write(tmp_path, "w.csv", WEATHER + "2019-01-02,55.5\n")
    assert daytable.load_days(good[0], weather).days["rh_percent"].tolist() == [40, 55.5, 70]


def test_days_without_weather_are_counted_not_dropped(tmp_path, good):
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-01-01,40\n2019-01-03,70\n")
    table = daytable.load_days(good[0], weather)
    assert table.n_days_without_weather == 1
    assert table.n_passes_without_weather == 2
    assert table.n_passes_used == 4
    assert f"{table.days_without_weather['date'].iloc[0]:%Y-%m-%d}" == "2019-01-02"
    assert table.accounting_holds()
    assert "days without weather: 2019-01-02" in str(table.summary())


def test_strict_mode_reports_the_first_bad_line_whatever_the_problem(tmp_path, good):
    header = "timestamp,speed_kmh,squeal\n"
    short_first = header + "2019-01-01T06:00:00Z,30\n2019-01-01T06:00:01Z,-1,0\n"
    bad_value_first = header + "2019-01-01T06:00:00Z,-1,0\n2019-01-01T06:00:01Z,30\n"
    for text, line, column in ((short_first, 2, None), (bad_value_first, 2, "speed_kmh")):
        with pytest.raises(InputError) as err:
            daytable.load_days(write(tmp_path, "p.csv", text), good[1])
        assert (err.value.line, err.value.column) == (line, column)


def test_blank_lines_do_not_shift_line_numbers(tmp_path, good):
    text = PASSES.replace("\n2019-01-02T07:00:00", "\n\n\n2019-01-02T07:00:00")
    text = text.replace("2019-01-03T07:00:00+10:30,35.0", "2019-01-03T07:00:00+10:30,-35.0")
    passes = write(tmp_path, "p.csv", text)
    with pytest.raises(InputError) as err:
        daytable.load_days(passes, good[1])
    assert err.value.line == 9 and err.value.column == "speed_kmh"


# ---------------------------------------------------------------- lenient mode and accounting

def test_lenient_mode_accounts_for_every_row(tmp_path):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n"
                   "2019-01-01T06:00:00+10:30,30,0\n"
                   "2019-01-01T06:00:01+10:30,-5,1\n"
                   "not a time,30,0\n"
                   "2019-01-01T06:00:03+10:30,30,maybe\n"
                   "2019-01-01T06:00:04+10:30,30\n"
                   "2019-01-02T06:00:00+10:30,25,1\n"
                   "2019-01-05T06:00:00+10:30,25,1\n")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-01-01,40\n2019-01-02,130\n"
                    "2019-01-05,50\n")
    rejects = tmp_path / "out" / "rejects.csv"
    table = daytable.load_days(passes, weather, lenient=True, rejects_path=rejects)
    assert table.n_passes_read == 7
    assert table.n_passes_rejected == 4
    assert table.n_passes_used == 2  # 2019-01-01 and 2019-01-05
    assert table.n_passes_without_weather == 1  # 2019-01-02: its RH was rejected
    assert table.accounting_holds()
    written = pd.read_csv(rejects)
    assert list(written.columns) == ["file", "line", "column", "reason", "value"]
    mine = written[written["file"].str.endswith("p.csv")]
    by_line = dict(zip(mine["line"], mine["reason"], strict=True))
    assert "must be > 0" in by_line[3]
    assert "cannot parse timestamp" in by_line[4]
    assert "squeal must be 0, 1, true or false" in by_line[5]
    assert "expected 3 fields, got 2" in by_line[6]
    assert "within 0-100" in written.loc[written["file"].str.endswith("w.csv"), "reason"].iloc[0]


def test_lenient_conflicting_weather_date_leaves_the_day_without_weather(tmp_path, good):
    weather = write(tmp_path, "w.csv", WEATHER + "2019-01-02,60\n")
    table = daytable.load_days(good[0], weather, lenient=True)
    assert table.n_days_without_weather == 1 and table.accounting_holds()
    assert (table.rejects["reason"] == "conflicting duplicate date").sum() == 2


# ------------------------------------------------------------------------------- bad input

BAD_PASSES = [
    ("missing column", "timestamp,speed,squeal\n2019-01-01T06:00:00Z,3,0\n", 1, "speed_kmh",
     "missing column 'speed_kmh'"),
    ("empty file", "", None, None, "file is empty"),
    ("whitespace only", "\n\n  \n", None, None, "file is empty"),
    ("header only", "timestamp,speed_kmh,squeal\n", None, None, "no rows"),
    ("semicolons", "timestamp;speed_kmh;squeal\n2019-01-01T06:00:00Z;3;0\n", 1, None,
     "comma-separated"),
    ("tabs", "timestamp\tspeed_kmh\tsqueal\n2019-01-01T06:00:00Z\t3\t0\n", 1, None,
     "comma-separated"),
    ("unparseable timestamp", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,3,0\n"
     "2019-13-45T06:00:00Z,3,0\n", 3, "timestamp", "cannot parse timestamp"),
    ("missing timestamp", "timestamp,speed_kmh,squeal\n,3,0\n", 2, "timestamp", "missing"),
    ("no offset", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00,3,0\n", 2, "timestamp",
     "no UTC offset"),
    ("non-numeric speed", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,fast,0\n", 2,
     "speed_kmh", "not a number: 'fast'"),
    ("negative speed", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,0\n"
     "2019-01-01T06:00:01Z,-3.5,0\n", 3, "speed_kmh", "must be > 0, got -3.5"),
    ("zero speed", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,0,0\n", 2, "speed_kmh",
     "must be > 0"),
    ("missing speed", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,,0\n", 2, "speed_kmh",
     "speed_kmh is missing"),
    ("infinite speed", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,inf,0\n", 2,
     "speed_kmh", "not a finite number"),
    ("squeal yes", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,yes\n", 2, "squeal",
     "squeal must be 0, 1, true or false, got 'yes'"),
    ("squeal 2", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,2\n", 2, "squeal",
     "got '2'"),
    ("missing squeal", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,\n", 2, "squeal",
     "squeal is missing"),
    ("short row", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,0\n"
     "2019-01-01T06:00:00Z,30\n", 3, None, "expected 3 comma-separated fields, got 2"),
    ("duplicate column", "timestamp,speed_kmh,squeal,squeal\n2019-01-01T06:00:00Z,3,0,0\n", 1,
     "squeal", "appears twice"),
    ("semicolon rows under a comma header", "timestamp,speed_kmh,squeal\n"
     "2019-01-01T06:00:00Z;3;0\n2019-01-01T07:00:00Z;3;0\n", 2, None,
     "is the file comma-separated?"),
    ("year far in the future", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,0\n"
     "3019-01-01T06:00:00Z,30,0\n", 3, "timestamp", "outside the years 1678-2261"),
    ("naive year far in the past", "timestamp,speed_kmh,squeal\n1500-01-01 06:00:00,30,0\n", 2,
     "timestamp", "outside the years"),
    ("utf-16", "\ufefftimestamp,speed_kmh,squeal\n".encode("utf-16-le"), None, None,
     "UTF-16 text"),
]


@pytest.mark.parametrize("case, text, line, column, fragment", BAD_PASSES,
                         ids=[c[0] for c in BAD_PASSES])
def test_bad_passes_give_one_located_error(tmp_path, good, case, text, line, column, fragment):
    passes = write(tmp_path, "bad.csv", text)
    with pytest.raises(InputError) as err:
        daytable.load_days(passes, good[1])
    assert fragment in err.value.message
    assert err.value.line == line
    assert err.value.column == column
    assert str(err.value).startswith(str(passes))


def test_dst_missing_local_times_are_errors(tmp_path, good):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-04-06 12:00:00,30,0\n"
                   "2019-10-06 02:30:00,30,0\n")
    with pytest.raises(InputError, match="does not exist") as err:
        daytable.load_days(passes, good[1], tz=ADELAIDE)
    assert err.value.line == 3


def test_a_repeated_local_hour_is_counted_on_its_certain_date(tmp_path):
    # 02:30 on 7 April 2019 happens twice in Adelaide: both instants fall on 7 April.
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-04-06 12:00:00,30,0\n"
                   "2019-04-07 02:30:00,30,0\n2019-04-07 02:30:00,31,1\n")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-04-06,50\n2019-04-07,60\n")
    table = daytable.load_days(passes, weather, tz=ADELAIDE)
    assert table.days["n_passes"].tolist() == [1, 2]
    assert table.n_passes_dst_resolved == 2
    assert "2 passes at a local time that happens twice" in str(table)
    # Written in Adelaide time, counted in Perth days: 02:30 ACDT is 00:00 AWST on the 7th,
    # 02:30 ACST is 01:00 AWST: one date, counted; 00:00-00:59 local in Adelaide would not be.
    fmt = PassesFormat(tz=ADELAIDE)
    assert daytable.load_days(passes, weather, tz="Australia/Perth",
                              reading=ReadOptions(passes_format=fmt)).n_passes_dst_resolved == 2


def test_missing_file_is_an_error(tmp_path, good):
    with pytest.raises(InputError, match="passes file not found"):
        daytable.load_days(tmp_path / "nope.csv", good[1])
    with pytest.raises(InputError, match="weather file not found"):
        daytable.load_days(good[0], tmp_path / "nope.csv")


@pytest.mark.parametrize("blob", [
    bytes(range(256)) * 4,
    b"\x89PNG\r\n\x1a\n" + bytes(200),
    b"timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,30,0\n\xff\xfe\xfa,30,0\n",
], ids=["random bytes", "png", "invalid utf-8 in a row"])
def test_binary_garbage_is_an_error(tmp_path, good, blob):
    passes = write(tmp_path, "garbage.csv", blob)
    with pytest.raises(InputError, match="binary|UTF-8"):
        daytable.load_days(passes, good[1])


def test_parquet_errors_name_the_row(tmp_path, good):
    frame = pd.DataFrame({"timestamp": pd.date_range("2019-01-01", periods=3, freq="h",
                                                     tz=ADELAIDE),
                          "speed_kmh": [30.0, 20.0, -1.0], "squeal": [True, False, True]})
    path = tmp_path / "p.parquet"
    frame.to_parquet(path)
    with pytest.raises(InputError) as err:
        daytable.load_days(path, good[1])
    assert str(err.value) == f"{path}: row 3: column speed_kmh: speed_kmh must be > 0, got -1.0"


def test_naive_parquet_timestamps_need_a_zone(tmp_path, good):
    frame = pd.DataFrame({"timestamp": pd.date_range("2019-01-01", periods=2, freq="h"),
                          "speed_kmh": [30.0, 20.0], "squeal": [True, False]})
    path = tmp_path / "p.parquet"
    frame.to_parquet(path)
    with pytest.raises(InputError, match="no time zone"):
        daytable.load_days(path, good[1])
    assert daytable.load_days(path, good[1], tz=ADELAIDE).days["n_passes"].tolist() == [2]


BAD_WEATHER = [
    ("rh above 100", "date,rh_percent\n2019-01-01,40\n2019-01-02,120\n", 3, "rh_percent",
     "read as 100 %), got 120"),
    ("rh 102.5 (above the tolerance)", "date,rh_percent\n2019-01-01,40\n2019-01-02,102.5\n", 3,
     "rh_percent", "within 0-100 % (up to 102 % read as 100 %), got 102.5"),
    ("rh -3", "date,rh_percent\n2019-01-01,-3\n", 2, "rh_percent", "read as 100 %), got -3"),
    ("rh below 0", "date,rh_percent\n2019-01-01,-1\n", 2, "rh_percent", "within 0-100"),
    ("sub-daily rh 103", "timestamp,rh_percent\n2019-01-01T06:00:00+10:30,50\n"
     "2019-01-01T07:00:00+10:30,103\n", 3, "rh_percent", "read as 100 %), got 103"),
    ("sub-daily naive time without zone", "timestamp,rh_percent\n2019-01-01T06:00:00,50\n", 2,
     "timestamp", "no UTC offset"),
    ("date far in the future", "date,rh_percent\n2019-01-01,40\n3019-01-01,40\n", 3, "date",
     "outside the years"),
    ("semicolons", "date;rh_percent\n2019-01-01;40\n", 1, None, "comma-separated"),
    ("binary", bytes(range(256)) * 4, None, None, "binary data"),
    ("rh not a number", "date,rh_percent\n2019-01-01,humid\n", 2, "rh_percent",
     "not a number"),
    ("bad date", "date,rh_percent\n2019-02-30,50\n", 2, "date", "not a calendar date"),
    ("conflicting duplicate", "date,rh_percent\n2019-01-01,40\n2019-01-02,50\n"
     "2019-01-01,41\n", 4, "date", "given twice with different rh_percent (40 on line 2"),
    ("no rh column", "date,humidity\n2019-01-01,40\n", 1, "rh_percent", "missing column"),
    ("no date column", "day,rh_percent\n2019-01-01,40\n", 1, "date", "missing column 'date'"),
    ("empty", "", None, None, "file is empty"),
]


@pytest.mark.parametrize("case, text, line, column, fragment", BAD_WEATHER,
                         ids=[c[0] for c in BAD_WEATHER])
def test_bad_weather_gives_one_located_error(tmp_path, good, case, text, line, column,
                                             fragment):
    weather = write(tmp_path, "w.csv", text)
    with pytest.raises(InputError) as err:
        daytable.load_days(good[0], weather)
    assert fragment in err.value.message
    assert (err.value.line, err.value.column) == (line, column)


def test_unknown_time_zone_is_an_error(good):
    with pytest.raises(SquealError, match="unknown time zone"):
        daytable.load_days(*good, tz="Mars/Olympus_Mons")


def test_local_day_from_instant_matches_pandas():
    rng = np.random.default_rng(3)
    instants = rng.integers(1_540_000_000, 1_640_000_000, 20_000) * 1000  # ms, 2018-2021
    ours = local_day_from_instant(instants, 10**6, ADELAIDE)
    local = pd.to_datetime(instants, unit="ms", utc=True).tz_convert(ADELAIDE)
    expected = (local.tz_localize(None).normalize() - pd.Timestamp(0)).days
    assert np.array_equal(ours, np.asarray(expected))


# ------------------------------------------------------------------------------------ CLI

def test_days_command_writes_the_table(good, tmp_path, capsys):
    out = tmp_path / "days.csv"
    status, stdout, stderr = run_cli("days", "--passes", str(good[0]), "--weather",
                                     str(good[1]), "--tz", ADELAIDE, "--out", str(out),
                                     capsys=capsys)
    assert status == 0
    assert any(line.startswith("passes read ") and line.split()[-1] == "6"
               for line in stderr.splitlines())
    back = daytable.days_from_csv(out)
    assert back["n_passes"].tolist() == [3, 2, 1]
    assert out.read_text().splitlines()[1].startswith("2019-01-01,3,1,40,")


def test_days_command_prints_to_stdout_without_out(good, capsys):
    status, stdout, _ = run_cli("days", "--passes", str(good[0]), "--weather", str(good[1]),
                                capsys=capsys)
    assert status == 0
    assert stdout.splitlines()[0] == "date,n_passes,n_squeal,rh_percent,mean_speed_kmh"
    assert len(stdout.splitlines()) == 4


@pytest.mark.parametrize("args, fragment", [
    (["--lenient"], "--lenient needs --rejects"),
    (["--rejects", "r.csv"], "--rejects needs --lenient"),
    (["--tz", "Nowhere/Land"], "unknown time zone"),
])
def test_days_command_argument_errors(good, capsys, args, fragment):
    status, stdout, stderr = run_cli("days", "--passes", str(good[0]), "--weather",
                                     str(good[1]), *args, capsys=capsys)
    assert status == 2 and stdout == ""
    assert len(stderr.strip().splitlines()) == 1 and fragment in stderr


def test_days_command_bad_file_is_one_line_status_2_no_traceback(tmp_path, good):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-01-01T06:00:00Z,x,0\n")
    result = subprocess.run([str(SQUEAL), "days", "--passes", str(passes), "--weather",
                             str(good[1])], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.strip() == (f"squeal: error: {passes}:2: column speed_kmh: "
                                      "not a number: 'x'")


# ------------------------------------------------------------- Parquet with the wrong types

def parquet(tmp_path: Path, name: str, **columns) -> Path:
    path = tmp_path / name
    pq.write_table(pa.table(columns), path)
    return path


STAMPS = ["2019-01-01T06:00:00+10:30", "2019-01-01T07:00:00+10:30"]
WRONG_TYPES = [
    ("float timestamps", {"timestamp": [1.5, 2.5], "speed_kmh": [30.0, 20.0], "squeal": [0, 1]},
     "timestamp", "has type double, expected ISO 8601 text or a timestamp column"),
    ("binary speed", {"timestamp": STAMPS, "speed_kmh": pa.array([b"30", b"x"]),
                      "squeal": [0, 1]}, "speed_kmh", "has type binary, expected numbers"),
    ("list squeal", {"timestamp": STAMPS, "speed_kmh": [30.0, 20.0],
                     "squeal": pa.array([[1], [0]])}, "squeal", "expected 0/1 or true/false"),
]


@pytest.mark.parametrize("case, columns, column, fragment", WRONG_TYPES,
                         ids=[c[0] for c in WRONG_TYPES])
def test_parquet_with_wrong_types_names_the_column(tmp_path, good, case, columns, column,
                                                   fragment):
    path = parquet(tmp_path, "p.parquet", **columns)
    with pytest.raises(InputError) as err:
        daytable.load_days(path, good[1])
    assert err.value.column == column and fragment in err.value.message


@pytest.mark.parametrize("columns, line, column, fragment", [
    ({"timestamp": STAMPS, "speed_kmh": ["30", "x"], "squeal": [0, 1]}, 2, "speed_kmh",
     "not a number: 'x'"),
    ({"timestamp": STAMPS, "speed_kmh": [30.0, 20.0], "squeal": [0.5, 1.0]}, 1, "squeal",
     "got '0.5'"),
    ({"timestamp": STAMPS, "speed_kmh": pa.array([30, None], pa.int64()), "squeal": [0, 1]},
     2, "speed_kmh", "speed_kmh is missing"),
    ({"timestamp": pa.array([1546300800000, 33103209600000], pa.timestamp("ms", ADELAIDE)),
      "speed_kmh": [30.0, 20.0], "squeal": [True, False]}, 2, "timestamp",
     "outside the years"),
    ({"timestamp": pa.array([1546300800000, 33103209600000], pa.timestamp("ms")),
      "speed_kmh": [30.0, 20.0], "squeal": [True, False]}, 2, "timestamp",
     "outside the years"),
], ids=["text speed", "squeal 0.5", "null speed", "tz-aware year 3019", "naive year 3019"])
def test_parquet_bad_values_name_the_row(tmp_path, good, columns, line, column, fragment):
    path = parquet(tmp_path, "p.parquet", **columns)
    with pytest.raises(InputError) as err:
        daytable.load_days(path, good[1], tz=ADELAIDE)
    assert (err.value.line, err.value.column) == (line, column)
    assert fragment in err.value.message
    assert str(err.value).startswith(f"{path}: row {line}: column {column}: ")


def test_parquet_dictionary_and_narrow_types_are_accepted(tmp_path, good):
    path = parquet(tmp_path, "p.parquet",
                   timestamp=pa.array(STAMPS).dictionary_encode(),
                   speed_kmh=pa.array([30.0, 20.0], pa.float32()),
                   squeal=pa.array([0, 1], pa.uint8()))
    table = daytable.load_days(path, good[1])
    assert table.days["n_passes"].tolist() == [2] and table.days["n_squeal"].tolist() == [1]


@pytest.mark.parametrize("which", ["passes", "weather"])
def test_truncated_parquet_is_an_error(tmp_path, good, which):
    whole = parquet(tmp_path, "whole.parquet", timestamp=STAMPS, speed_kmh=[30.0, 20.0],
                    squeal=[0, 1])
    broken = write(tmp_path, "broken.parquet", whole.read_bytes()[:60])
    args = (broken, good[1]) if which == "passes" else (good[0], broken)
    with pytest.raises(InputError, match="cannot read Parquet file"):
        daytable.load_days(*args)


def test_weather_parquet_with_a_float_date_is_an_error(tmp_path, good):
    path = parquet(tmp_path, "w.parquet", date=[1.0], rh_percent=[50.0])
    with pytest.raises(InputError) as err:
        daytable.load_days(good[0], path)
    assert err.value.column == "date" and "expected YYYY-MM-DD" in err.value.message


# ------------------------------------------------------------- nothing is silently dropped

def test_weather_rows_without_a_reading_are_counted(tmp_path, good):
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2019-01-01,40\n2019-01-02,\n"
                    "2019-01-03,70\n")
    table = daytable.load_days(good[0], weather, tz=ADELAIDE)
    assert (table.n_weather_rows_read, table.n_weather_rows_unused) == (3, 1)
    assert table.n_days_without_weather == 1 and table.accounting_holds()
    lines = str(table.summary()).splitlines()
    for label, value in (("weather rows read", "3"), ("  without a reading", "1"),
                         ("days with a daily mean RH", "2"),
                         ("days are local calendar days in", "Australia/Adelaide")):
        assert any(line.startswith(label) and line.split()[-1] == value for line in lines)
    assert table.as_dict()["n_weather_rows_unused"] == 1
    assert table.as_dict()["tz"] == "Australia/Adelaide"


def test_summary_without_used_passes_says_so(tmp_path, good):
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2020-01-01,40\n")
    table = daytable.load_days(good[0], weather)
    summary = str(table.summary())
    assert any(line.startswith("mean speed of used passes [km/h]") and line.endswith("none used")
               for line in summary.splitlines())
    assert "nan" not in summary.lower() and "(no --tz)" in summary
    assert table.as_dict()["mean_speed_kmh"] is None and table.as_dict()["tz"] is None
    assert "<table" in table.summary()._repr_html_()


def test_lenient_rejects_name_file_line_column_and_reason(tmp_path, good):
    passes = write(tmp_path, "p.csv", PASSES + "2019-01-03T08:00:00+10:30,30,yes,,W5\n"
                   "3019-01-03T08:00:00+10:30,30,0,,W5\n")
    weather = write(tmp_path, "w.csv", WEATHER + "2019-01-04,103\n")
    rejects = tmp_path / "rejects.csv"
    table = daytable.load_days(passes, weather, lenient=True, rejects_path=rejects)
    assert table.n_passes_rejected == 2 and table.n_weather_rows_rejected == 1
    written = pd.read_csv(rejects)
    assert written[["line", "column"]].values.tolist() == [[8, "squeal"], [9, "timestamp"],
                                                           [5, "rh_percent"]]
    assert written["reason"].str.len().min() > 10


# ------------------------------------------------- every bad input through the command line

CLI_CASES = ([(f"passes: {c[0]}", "passes", c[1], c[2]) for c in BAD_PASSES]
             + [(f"weather: {c[0]}", "weather", c[1], c[2]) for c in BAD_WEATHER])


@pytest.mark.parametrize("command", ["days", "fit"])
@pytest.mark.parametrize("case, which, text, line", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_every_bad_input_is_one_located_line_and_status_2(tmp_path, good, capsys, command, case,
                                                          which, text, line):
    bad = write(tmp_path, "bad.csv", text)
    passes, weather = (bad, good[1]) if which == "passes" else (good[0], bad)
    status, stdout, stderr = run_cli(command, "--passes", str(passes), "--weather",
                                     str(weather), capsys=capsys)
    assert status == 2 and stdout == ""
    assert len(stderr.splitlines()) == 1 and "Traceback" not in stderr
    where = f"{bad}:{line}:" if line is not None else f"{bad}: "
    assert stderr.startswith(f"squeal: error: {where}")
