"""Regression tests by class of hostile input: every input is read exactly, or refused in one
line.

Each test is one class (offsets, zones, text files, implausible values, option
ranges, tracebacks): exit status 0 with the numbers the input implies, or 2 with one line naming
file, line and column -- never a traceback, never a silently misread row.
"""

from __future__ import annotations

import json
import re

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from cli_runner import error_line

from squeal.io import daytable

WEATHER = "date,rh_percent\n2019-02-28,40\n2019-03-01,50\n2019-03-02,60\n"






def write(tmp_path, name: str, text: str, newline: str = "\n"):
    (tmp_path / name).write_bytes(text.replace("\n", newline).encode())
    return name


def days_of(result) -> list[str]:
    status, out, err = result
    assert status == 0, err
    return out.strip().splitlines()[1:]


# ------------------------------------------------------------------------------------------
# Offsets: every ISO 8601 form read exactly, the rest refused
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("stamp, tz, day", [
    ("2019-03-01T09:00:00+10", None, "2019-03-01"),
    ("2019-03-01T09:00:00+10", "Australia/Brisbane", "2019-03-01"),
    ("2019-03-01T00:10:00+1030", "Australia/Adelaide", "2019-03-01"),
    ("2019-03-01T00:10:00+10:30", "Australia/Adelaide", "2019-03-01"),
    ("2019-02-28T23:50:00Z", "Australia/Brisbane", "2019-03-01"),
    ("2019-02-28T13:50:00Z", "Australia/Brisbane", "2019-02-28"),
    ("2019-03-01T23:30:00-03", None, "2019-03-01"),
    ("2019-03-01T23:30:00-03", "Australia/Brisbane", "2019-03-02"),
    ("2019-03-01 09:00:00.25+10", "Australia/Brisbane", "2019-03-01"),
])
def test_every_offset_form_is_read_exactly(tmp_path, run, stamp, tz, day):
    passes = write(tmp_path, "p.csv", f"timestamp,speed_kmh,squeal\n{stamp},30,0\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    extra = ["--tz", tz] if tz else []
    assert days_of(run("days", "--passes", passes, "--weather", weather, *extra)) == [
        f"{day},1,0,{ {'2019-02-28': 40, '2019-03-01': 50, '2019-03-02': 60}[day]},30"]


@pytest.mark.parametrize("stamp", [
    "2019-03-01T09:00:00+5", "2019-03-01T09:00:00+10:30:00", "2019-3-1T09:00:00+10",
    "2019-03-01T09:00:00 +10:00", "20190301T090000+1000", "2019-03-01T09:00:00+10:3",
])
def test_other_offset_forms_are_refused_not_guessed(tmp_path, run, stamp):
    passes = write(tmp_path, "p.csv", f"timestamp,speed_kmh,squeal\n{stamp},30,0\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    line = error_line(run("days", "--passes", passes, "--weather", weather, "--tz",
                          "Australia/Brisbane"))
    assert "p.csv:2: column timestamp: cannot parse timestamp" in line


def test_sub_daily_weather_with_hour_offsets_is_averaged_on_the_right_day(tmp_path, run):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-03-01T09:00:00+10,30,0\n")
    weather = write(tmp_path, "w.csv", "timestamp,rh_percent\n2019-03-01T03:00:00+10,70\n"
                    "2019-03-01T06:00:00+10,50\n2019-03-01T12:00:00+10,70\n"
                    "2019-03-01T23:30:00+10,90\n2019-03-02T00:30:00+10,10\n")
    assert days_of(run("days", "--passes", passes, "--weather", weather, "--tz",
                       "Australia/Brisbane")) == ["2019-03-01,1,0,70,30,4"]


# ------------------------------------------------------------------------------------------
# Zones
# ------------------------------------------------------------------------------------------

def test_a_zone_only_zoneinfo_knows_is_refused_with_a_hint(tmp_path, run):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-03-01T09:00:00,30,0\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    line = error_line(run("days", "--passes", passes, "--weather", weather, "--tz",
                          "posix/Australia/Adelaide"))
    assert "'posix/Australia/Adelaide'" in line and "try 'Australia/Adelaide'" in line
    assert "unknown time zone" in error_line(
        run("days", "--passes", passes, "--weather", weather, "--tz", "Mars/Olympus"))


@pytest.mark.parametrize("zone, ok", [("Mars/Olympus", False), ("+10:00", True),
                                      ("Australia/Adelaide", True)])
def test_parquet_column_zones(tmp_path, run, zone, ok):
    table = pa.table({"timestamp": pa.array([0], pa.timestamp("ms", zone)),
                      "speed_kmh": [30.0], "squeal": [True]})
    pq.write_table(table, tmp_path / "p.parquet")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n1970-01-01,50\n")
    result = run("days", "--passes", "p.parquet", "--weather", weather)
    if ok:
        assert days_of(result) == ["1970-01-01,1,1,50,30"]
    else:
        line = error_line(result)
        assert "p.parquet: column timestamp: timestamp column has an unknown time zone" in line
        assert days_of(run("days", "--passes", "p.parquet", "--weather", weather, "--tz",
                           "UTC")) == ["1970-01-01,1,1,50,30"]


# ------------------------------------------------------------------------------------------
# Text files: header whitespace, line numbers, duplicates
# ------------------------------------------------------------------------------------------

PASSES = ("timestamp,speed_kmh,squeal\n"
          "2019-03-01T09:00:00+10:30,30,0\n2019-03-01T10:00:00+10:30,20,1\n"
          "2019-03-02T09:00:00+10:30,40,0\n")


def test_header_names_are_matched_after_stripping_whitespace(tmp_path, run):
    clean = write(tmp_path, "clean.csv", PASSES)
    spaced = write(tmp_path, "spaced.csv", PASSES.replace(
        "timestamp,speed_kmh,squeal", " timestamp , speed_kmh,\tsqueal "))
    weather = write(tmp_path, "w.csv", WEATHER)
    assert (days_of(run("days", "--passes", spaced, "--weather", weather))
            == days_of(run("days", "--passes", clean, "--weather", weather)))


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_line_numbers_are_physical_lines_for_every_line_end(tmp_path, run, newline):
    text = PASSES + "\n2019-03-02T10:00:00+10:30,abc,1\n"  # an empty line, then line 6
    passes = write(tmp_path, "p.csv", text, newline)
    weather = write(tmp_path, "w.csv", WEATHER)
    assert "p.csv:6: column speed_kmh: not a number: 'abc'" in error_line(
        run("days", "--passes", passes, "--weather", weather))


def test_line_numbers_after_quoted_newlines_and_stray_crs(tmp_path, run):
    text = ('timestamp,speed_kmh,squeal,note\n2019-03-01T09:00:00+10:30,30,0,"two\nlines"\n'
            "2019-03-01T10:00:00+10:30,30\r,0,x\n"  # a stray CR: two short rows, lines 4, 5
            "2019-03-01T11:00:00+10:30,-1,1,x\n2019-03-02T09:00:00+10:30,20,1,x\n")
    passes = write(tmp_path, "p.csv", text)
    weather = write(tmp_path, "w.csv", WEATHER)
    status, _, err = run("days", "--passes", passes, "--weather", weather, "--lenient",
                         "--rejects", "r.csv")
    assert status == 0, err
    rejects = daytable.pd.read_csv(tmp_path / "r.csv")
    assert rejects["line"].tolist() == [4, 5, 6]
    assert rejects["reason"].tolist()[:2] == [f"expected 4 fields, got {k}" for k in (2, 3)]
    assert "must be > 0" in rejects["reason"].iloc[2]
    assert error_line(run("days", "--passes", passes, "--weather", weather)).startswith(
        "squeal: error: p.csv:4: expected 4 comma-separated fields, got 2")


def test_exact_repeats_are_kept_and_said(tmp_path, run):
    # Two axles of one train in one second at one speed are equal rows: kept and counted.
    text = PASSES + "2019-03-01T09:00:00+10:30,30,0\n2019-03-01T09:00:00+10:30,30,1\n"
    passes = write(tmp_path, "p.csv", text)
    weather = write(tmp_path, "w.csv", WEATHER)
    status, out, err = run("days", "--passes", passes, "--weather", weather)
    assert status == 0, err
    assert out.splitlines()[1] == "2019-03-01,4,2,50,27.5"
    assert "1 rows repeat an earlier row exactly: kept" in "\n".join(err)
    table = daytable.load_days(tmp_path / passes, tmp_path / weather)
    assert table.n_passes_repeated == 1 and table.n_passes_used == 5
    assert table.accounting_holds()
    status, out, err = run("days", "--passes", passes, "--weather", weather, "--drop-repeats")
    assert status == 0, err
    assert out.splitlines()[1] == "2019-03-01,3,2,50,26.6667"
    assert re.search(r"of them exact repeats dropped\s+1\n", "\n".join(err) + "\n")


def test_duplicate_rows_of_one_axle_are_their_own_reason(tmp_path, run):
    text = ("timestamp,speed_kmh,squeal,axle_id\n2019-03-01T09:00:00+10:30,30,0,1\n"
            "2019-03-01T09:00:00+10:30,30,0,2\n2019-03-01T09:00:00+10:30,30,0,1\n")
    passes = write(tmp_path, "p.csv", text)
    weather = write(tmp_path, "w.csv", WEATHER)
    assert "p.csv:4: duplicate row: every field equals line 2, axle_id included" in error_line(
        run("days", "--passes", passes, "--weather", weather))
    status, _, err = run("days", "--passes", passes, "--weather", weather, "--lenient",
                         "--rejects", "r.csv")
    assert status == 0
    assert re.search(r"of them duplicate rows\s+1\n", "\n".join(err) + "\n")
    table = daytable.load_days(tmp_path / passes, tmp_path / weather, lenient=True)
    assert table.n_passes_duplicate == 1 and table.n_passes_used == 2
    assert table.accounting_holds()


def test_duplicates_in_parquet_compare_every_column(tmp_path, run):
    table = pa.table({"timestamp": pa.array([0, 0, 0], pa.timestamp("ms", "UTC")),
                      "speed_kmh": [30.0, 30.0, 30.0], "squeal": [True, True, True],
                      "axle_id": [1, 2, 1]})
    pq.write_table(table, tmp_path / "p.parquet")
    weather = write(tmp_path, "w.csv", "date,rh_percent\n1970-01-01,50\n")
    assert "p.parquet: row 3: duplicate row: every field equals row 1" in error_line(
        run("days", "--passes", "p.parquet", "--weather", weather, "--tz", "UTC"))


# ------------------------------------------------------------------------------------------
# Plausible values
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("speed", ["100000", "1e308", "251"])
def test_speeds_above_the_ceiling_are_bad_rows(tmp_path, run, speed):
    passes = write(tmp_path, "p.csv", PASSES + f"2019-03-02T10:00:00+10:30,{speed},0\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    assert f"p.csv:5: column speed_kmh: speed_kmh {speed} is above the ceiling 250 " \
           "(--max-speed-kmh)" in error_line(run("days", "--passes", passes, "--weather",
                                                 weather))
    if speed != "1e308":
        assert days_of(run("days", "--passes", passes, "--weather", weather,
                           "--max-speed-kmh", "1e6"))[-1].startswith("2019-03-02,2,0,60,")


def test_a_day_table_never_holds_a_non_finite_number():
    frame = daytable.pd.DataFrame({"date": daytable.pd.to_datetime(["2019-01-01"]),
                                   "n_passes": [1], "mean_speed_kmh": [float("inf")]})
    with pytest.raises(daytable.SquealError, match="non-finite"):
        daytable.write_days(frame, daytable.io.StringIO())


@pytest.mark.parametrize("options, fragment", [
    (["--bin-width", "1e-300"], "more than 200 bins"),
    (["--bin-width", "1e-4"], "more than 200 bins"),
    (["--mu0", "1e308"], "must stay within (0, 2)"),
    (["--mu0", "0.1", "--mu1", "-0.0022"], "must stay within (0, 2)"),
    (["--mu1", "1e-300"], "beta cannot be fitted"),
    (["--mu1", "0"], "must not be 0"),
])
@pytest.mark.parametrize("mode", [[], ["--by", "site"]], ids=["one site", "by site"])
def test_fit_options_are_range_checked_up_front(tmp_path, run, options, fragment, mode):
    # The same checks (cli.options.check_model_options) before any file is read, for one site
    # and for a network of sites.
    assert fragment in error_line(run("fit", "--passes", "missing.csv", "--weather", "w.csv",
                                      *mode, *options))


def test_predict_never_prints_non_finite_json(run):
    line = error_line(run("predict", "--rh", "50", "--sd-speed-kmh", "1e-308", "--json"))
    assert "not a finite number" in line
    status, out, _ = run("predict", "--rh", "50", "--json")
    assert status == 0 and json.loads(out)["kappa"] > 0


def test_no_pass_on_a_weather_day_is_an_error_not_an_empty_table(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    weather = write(tmp_path, "w.csv", "date,rh_percent\n2020-01-01,50\n")
    assert "no pass falls on a day with weather" in error_line(
        run("days", "--passes", passes, "--weather", weather, "--out", "d.csv"))
    assert not (tmp_path / "d.csv").exists()


# ------------------------------------------------------------------------------------------
# BoM files that used to give tracebacks
# ------------------------------------------------------------------------------------------

BOM_DWO = ('"Daily Weather Observations for X"\n\n'
           ',"Date","Minimum temperature (°C)","9am relative humidity (%)",'
           '"3pm relative humidity (%)"\n'
           ',2019-3-1,10,60,40\n,9999-1-1,10,60,40\n')


def test_a_bom_daily_file_dated_9999_is_one_line_or_a_reject(tmp_path, run):
    (tmp_path / "bom.csv").write_bytes(BOM_DWO.encode("cp1252"))
    passes = write(tmp_path, "p.csv", PASSES)
    assert "bom.csv:5: column Date: date 9999-1-1 is outside the years 1678-2261" in error_line(
        run("days", "--passes", passes, "--weather", "bom.csv"))
    status, out, err = run("days", "--passes", passes, "--weather", "bom.csv", "--lenient",
                           "--rejects", "r.csv")
    assert status == 0, err
    assert out.strip().splitlines()[1:] == ["2019-03-01,2,1,50,25"]
    assert "outside the years" in (tmp_path / "r.csv").read_text()


def test_a_bom_half_hourly_file_whose_rh_is_the_last_column(tmp_path, run):
    header = ("hm,Station Number,Year Month Day Hour Minutes in YYYY,MM,DD,HH24,MI format in "
              "Local time,Relative humidity in percentage %")
    write(tmp_path, "hm.txt", header + "\nhm,023000,2019,03,01,09,00, 55\n"
          "hm,023000,2019,03,01,09,30, 57\n")
    passes = write(tmp_path, "p.csv", PASSES)
    assert days_of(run("days", "--passes", passes, "--weather", "hm.txt", "--tz",
                       "Australia/Adelaide", "--min-readings", "2")) == ["2019-03-01,2,1,56,25,2"]


def test_an_unreadable_input_is_one_line(tmp_path, run, monkeypatch):
    passes = write(tmp_path, "p.csv", PASSES)
    weather = write(tmp_path, "w.csv", WEATHER)
    real_open = daytable.Path.open

    def refuse(self, *args, **kw):
        if self.name == "p.csv":
            raise PermissionError(13, "Permission denied", str(self))
        return real_open(self, *args, **kw)

    monkeypatch.setattr(daytable.Path, "open", refuse)
    assert error_line(run("days", "--passes", passes, "--weather", weather)) == (
        "squeal: error: p.csv: cannot read passes file: Permission denied")


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_bom_readers_number_lines_like_every_other_reader(tmp_path, run, newline):
    """One line definition and one check engine for the BoM readers too."""
    text = BOM_DWO.replace(",9999-1-1,10,60,40", ",2019-3-2,10,wet,40")
    (tmp_path / "bom.csv").write_bytes(text.replace("\n", newline).encode("cp1252"))
    passes = write(tmp_path, "p.csv", PASSES)
    assert ("bom.csv:5: column 9am relative humidity (%): relative humidity is not a number: "
            "'wet'") in error_line(run("days", "--passes", passes, "--weather", "bom.csv"))


def test_files_that_disagree_about_a_date_go_through_the_one_duplicate_routine(tmp_path):
    from squeal.io import weather

    a = write(tmp_path, "a.csv", "date,rh_percent\n2019-03-01,50\n2019-03-02,60\n")
    b = write(tmp_path, "b.csv", "date,rh_percent\n2019-03-01,55\n2019-03-02,60\n")
    with pytest.raises(daytable.SquealError, match="disagree about 2019-03-01"):
        weather.read_weather([tmp_path / a, tmp_path / b])
    read = weather.read_weather([tmp_path / a, tmp_path / b], lenient=True)
    assert read.days["date"].dt.strftime("%Y-%m-%d").tolist() == ["2019-03-02"]
    assert sorted(read.rejects["file"]) == [str(tmp_path / a), str(tmp_path / b)]
    assert set(read.rejects["reason"]) == {"conflicting duplicate date"}
