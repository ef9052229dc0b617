"""The reader layer's hostile corpus, by family: every input read exactly, or refused in one line.

Families: time stamps (range, zones, the repeated hour), weather (repeats, clock fields, the
humidity tolerance, enough readings, the weather's own zone, sites), passes (several files,
repeated rows, sites), format files, the campaign manifest, the environment (file names that
are not UTF-8). Each case: exit 0 with the numbers the input implies, or exit 2 with one line
naming file, line and column -- never a traceback, never a silently misread row.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from cli_runner import error_line

from squeal.errors import InputError

WEATHER = "date,rh_percent\n2019-03-01,50\n2019-03-02,60\n"
PASSES = ("timestamp,speed_kmh,squeal\n2019-03-01T09:00:00+10:00,30,0\n"
          "2019-03-01T10:00:00+10:00,20,1\n2019-03-02T09:00:00+10:00,40,0\n")






def days_of(result) -> list[str]:
    status, out, err = result
    assert status == 0, err
    return out.strip().splitlines()[1:]


def write(folder: Path, name: str, text: str) -> str:
    (folder / name).write_text(text)
    return name


# ------------------------------------------------------------------------------ time stamps

@pytest.mark.parametrize("stamp", ["1677-09-21T12:00:00Z", "1677-12-31T23:00:00+05:00",
                                   "2262-04-12T00:00:00Z", "1500-01-01T00:00:00Z",
                                   "1677-09-21 12:00:00"])
@pytest.mark.parametrize("tz", [None, "Australia/Brisbane"])
def test_time_stamps_outside_the_engines_range_are_refused_not_wrapped(tmp_path, run, stamp,
                                                                       tz):
    passes = write(tmp_path, "p.csv", PASSES + f"{stamp},30,0\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    if tz is None and "T" not in stamp:
        tz = "UTC"
    line = error_line(run("days", "--passes", passes, "--weather", weather,
                          *(["--tz", tz] if tz else [])))
    assert f"p.csv:5: column timestamp: timestamp '{stamp}' is outside the years 1678-2261" \
        in line


def test_a_formatted_time_stamp_outside_the_range_is_refused(tmp_path, run):
    write(tmp_path, "p.csv", "Date,Speed,Sq\n01/03/2019 09:00,30,0\n21/09/1677 12:00,30,0\n")
    write(tmp_path, "f.toml", 'timestamp = "Date"\ntimestamp_format = "%d/%m/%Y %H:%M"\n'
          'speed_kmh = "Speed"\nsqueal = "Sq"\ntz = "+10:00"\n')
    write(tmp_path, "w.csv", WEATHER)
    assert "p.csv:3: column Date: timestamp '21/09/1677 12:00' is outside the years" in \
        error_line(run("days", "--passes", "p.csv", "--passes-format", "f.toml", "--weather",
                       "w.csv"))


@pytest.mark.parametrize("zone, ok", [("+10:00", True), ("+1000", True), ("UTC+10:00", True),
                                      ("+15:00", False), ("localtime", False),
                                      ("+10:60", False)])
def test_fixed_offsets_are_zones_and_machine_zones_are_not(tmp_path, run, zone, ok):
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-03-01 23:30:00,30,1\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    result = run("days", "--passes", passes, "--weather", weather, "--tz", zone)
    if ok:
        assert days_of(result) == ["2019-03-01,1,1,50,30"]
    else:
        assert "--tz" in error_line(result) or zone in error_line(result)


def test_a_repeated_hour_on_two_dates_is_still_ambiguous(tmp_path, run):
    # Written in Adelaide time, counted in UTC+9:30... days: 02:30 on 7 April 2019 in Adelaide is
    # 16:00 or 17:00 UTC on the 6th; counted in a zone 8 h ahead of UTC it is 00:00 or 01:00 on
    # the 7th (one date, counted), in a zone 7 h 30 ahead 23:30 on the 6th or 00:30 on the 7th
    # (two dates: refused, or rejected with --lenient).
    write(tmp_path, "p.csv", "t,v,s\n2019-04-06 12:00:00,30,0\n2019-04-07 02:30:00,30,1\n")
    write(tmp_path, "f.toml", 'timestamp = "t"\nspeed_kmh = "v"\nsqueal = "s"\n'
          'tz = "Australia/Adelaide"\ntimestamp_format = "%Y-%m-%d %H:%M:%S"\n')
    write(tmp_path, "w.csv", "date,rh_percent\n2019-04-06,50\n2019-04-07,60\n")
    base = ["days", "--passes", "p.csv", "--passes-format", "f.toml", "--weather", "w.csv"]
    assert days_of(run(*base, "--tz", "+08:00")) == ["2019-04-06,1,0,50,30",
                                                       "2019-04-07,1,1,60,30"]
    assert "p.csv:3: column t: ambiguous local time '2019-04-07 02:30:00'" in error_line(
        run(*base, "--tz", "+07:30"))
    status, out, err = run(*base, "--tz", "+07:30", "--lenient", "--rejects", "r.csv")
    assert status == 0 and out.splitlines()[1:] == ["2019-04-06,1,0,50,30"]


# ---------------------------------------------------------------------------------- weather

def test_sub_daily_exact_repeats_are_merged_and_conflicts_refused(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    readings = "".join(f"2019-03-01T{h:02d}:00:00+10:00,{40 + h}\n" for h in (1, 7, 13, 19))
    write(tmp_path, "w.csv", "timestamp,rh_percent\n" + readings
          + "2019-03-01T13:00:00+10:00,53\n")
    status, out, err = run("days", "--passes", passes, "--weather", "w.csv", "--tz", "+10:00")
    assert status == 0 and out.splitlines()[1] == "2019-03-01,2,1,50,25,4"
    assert any(line.split()[-1] == "1" for line in err if "exact repeats merged" in line)
    write(tmp_path, "w.csv", "timestamp,rh_percent\n" + readings
          + "2019-03-01T13:00:00+10:00,54\n")
    line = error_line(run("days", "--passes", passes, "--weather", "w.csv", "--tz", "+10:00"))
    assert ("w.csv:6: column rh_percent: two readings at 2019-03-01T13:00:00+10:00 with "
            "different rh_percent (53 on line 4, 54 here)") in line
    status, out, err = run("days", "--passes", passes, "--weather", "w.csv", "--tz", "+10:00",
                           "--lenient", "--rejects", "r.csv", "--min-readings", "3")
    assert status == 0 and out.splitlines()[1] == "2019-03-01,2,1,49,25,3"
    assert (tmp_path / "r.csv").read_text().count("conflicting readings at one instant") == 2


HM_HEADER = ("hm,Station Number,Year Month Day Hour Minutes in YYYY,MM,DD,HH24,MI format in "
             "Local time,Year Month Day Hour Minutes in YYYY,MM,DD,HH24,MI format in Local "
             "standard time,Relative humidity in percentage %,Quality of relative humidity,#")


def _hm(rows) -> str:
    return HM_HEADER + "\n" + "".join(
        f"hm,023000,{lo},{st}, {rh},N,#\n" for lo, st, rh in rows)


def _hm_day(day="01", month="03"):
    return [(f"2019,{month},{day},{h:02d},00", f"2019,{month},{day},{h - 1:02d},00", 50 + h)
            for h in (3, 9, 15, 21)]


@pytest.mark.parametrize("clock", ["2019,03,01,24,00", "2019,03,01,25,00", "2019,03,01,99,00",
                                   "2019,03,01,-1,00", "2019,03,01,12,60", "2019,02,30,12,00",
                                   "2019,03,01,12.5,00", "2019,03,01,1e1,00",
                                   "2019,03,01,+5,00", "2019,03,01,12.0,00"])
def test_impossible_bom_clock_fields_are_refused(tmp_path, run, clock):
    passes = write(tmp_path, "p.csv", PASSES)
    write(tmp_path, "hm.txt", _hm(_hm_day() + [(clock, "2019,03,01,10,00", 60)]))
    line = error_line(run("days", "--passes", passes, "--weather", "hm.txt"))
    assert ("hm.txt:6: column Year Month Day Hour Minutes in YYYY: no clock reading in the "
            f"YYYY,MM,DD,HH24,MI columns: '{clock}'") in line
    status, out, _ = run("days", "--passes", passes, "--weather", "hm.txt", "--lenient",
                         "--rejects", "r.csv")
    assert status == 0 and out.splitlines()[1].startswith("2019-03-01,2,1,")


def test_bom_local_and_standard_times_must_agree(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    rows = [(lo, lo, rh) for lo, _, rh in _hm_day()]  # no daylight saving: the same clock
    write(tmp_path, "hm.txt", _hm(rows + [("2019,03,01,12,00", "2019,03,01,09,00", 60)]))
    assert "hm.txt:6" in error_line(run("days", "--passes", passes, "--weather", "hm.txt"))
    # in Brisbane (no daylight saving) local time is standard time: an hour apart is wrong
    write(tmp_path, "hm.txt", _hm(_hm_day()))
    assert "but +0 min in Australia/Brisbane" in error_line(
        run("days", "--passes", passes, "--weather", "hm.txt", "--tz", "Australia/Brisbane"))


def test_bom_half_hourly_repeats_are_merged_and_conflicts_refused(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    day = [(lo, lo, rh) for lo, _, rh in _hm_day()]
    write(tmp_path, "hm.txt", _hm(day + [day[1]]))
    assert days_of(run("days", "--passes", passes, "--weather", "hm.txt")) == [
        "2019-03-01,2,1,62,25,4"]
    write(tmp_path, "hm.txt", _hm(day + [(day[1][0], day[1][1], 77)]))
    assert ("hm.txt:6: column Relative humidity in percentage %: two readings at 2019-03-01 "
            "09:00 with different Relative humidity in percentage % (59 on line 3, 77 here)"
            ) in error_line(run("days", "--passes", passes, "--weather", "hm.txt"))


@pytest.mark.parametrize("reading, shown", [("101", "100"), ("102", "100"), ("-0", "0"),
                                            ("-0.0", "0")])
def test_one_humidity_tolerance_for_every_layout(tmp_path, run, reading, shown):
    passes = write(tmp_path, "p.csv", PASSES)
    write(tmp_path, "w.csv", f"date,rh_percent\n2019-03-01,{reading}\n2019-03-02,60\n")
    status, out, err = run("days", "--passes", passes, "--weather", "w.csv")
    assert status == 0 and out.splitlines()[1] == f"2019-03-01,2,1,{shown},25"
    clipped = [line.split()[-1] for line in err if "above 100 % read as 100 %" in line]
    assert clipped == ["1" if shown == "100" else "0"]
    write(tmp_path, "w.csv", "date,rh_percent\n2019-03-01,102.1\n")
    assert "w.csv:2: column rh_percent" in error_line(
        run("days", "--passes", passes, "--weather", "w.csv"))


def test_three_afternoon_readings_are_not_a_days_mean(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    write(tmp_path, "w.csv", "timestamp,rh_percent\n" + "".join(
        f"2019-03-01T{h}:00:00+10:00,{v}\n" for h, v in ((13, 30), (14, 29), (15, 29.5)))
        + "".join(f"2019-03-02T{h:02d}:00:00+10:00,60\n" for h in range(24)))
    status, out, err = run("days", "--passes", passes, "--weather", "w.csv", "--tz", "+10:00")
    assert status == 0 and out.splitlines()[1:] == ["2019-03-02,1,0,60,40,24"]
    assert any("without a daily mean" in line and "2019-03-01" in line for line in err)
    assert days_of(run("days", "--passes", passes, "--weather", "w.csv", "--tz", "+10:00",
                       "--min-readings", "3"))[0] == "2019-03-01,2,1,29.5,25,3"


def test_a_standard_time_station_is_read_in_its_own_zone(tmp_path, run):
    # Sydney in March keeps daylight time (UTC+11); the station writes UTC+10: its 23:30
    # reading is 00:30 of the next local day.
    passes = write(tmp_path, "p.csv", "timestamp,speed_kmh,squeal\n2019-03-02 12:00:00,30,0\n")
    write(tmp_path, "w.csv", "timestamp,rh_percent\n" + "".join(
        f"2019-03-01 {h:02d}:30:00,{10 if h == 23 else 50}\n" for h in range(24))
        + "".join(f"2019-03-02 {h:02d}:30:00,50\n" for h in range(24)))
    base = ["days", "--passes", passes, "--weather", "w.csv", "--tz", "Australia/Sydney"]
    own = days_of(run(*base, "--weather-tz", "+10:00"))
    assert own == ["2019-03-02,1,0,48.3333,30,24"]  # (23 x 50 + 10) / 24
    assert days_of(run(*base)) == ["2019-03-02,1,0,50,30,24"]


def test_a_weather_table_with_two_sites_is_refused_for_one_site(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    write(tmp_path, "w.csv", "site,date,rh_percent\nA,2019-03-01,50\nB,2019-03-01,70\n")
    assert "w.csv:3: column site: a second site 'B' (line 2 has 'A')" in error_line(
        run("days", "--passes", passes, "--weather", "w.csv"))
    write(tmp_path, "w.csv", "site,date,rh_percent\nA,2019-03-01,50\nA,2019-03-02,60\n")
    assert days_of(run("days", "--passes", passes, "--weather", "w.csv"))[0] == \
        "2019-03-01,2,1,50,25"


# ----------------------------------------------------------------------------------- passes

def test_a_passes_file_with_two_sites_is_refused_without_by_site(tmp_path, run):
    write(tmp_path, "p.csv", "site,timestamp,speed_kmh,squeal\n"
          "A,2019-03-01T09:00:00+10:00,30,0\nB,2019-03-01T10:00:00+10:00,20,1\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    assert "p.csv:3: column site: a second site 'B' (line 2 has 'A'): give --by site" in \
        error_line(run("days", "--passes", "p.csv", "--weather", weather))


def test_a_second_site_in_another_file_is_refused_too(tmp_path, run):
    header = "site,timestamp,speed_kmh,squeal\n"
    write(tmp_path, "a.csv", header + "A,2019-03-01T09:00:00+10:00,30,0\n")
    write(tmp_path, "b.csv", header + "B,2019-03-01T10:00:00+10:00,20,1\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    assert "b.csv:2: column site: a second site 'B' (a.csv:2 has 'A'): give --by site" in \
        error_line(run("days", "--passes", "a.csv", "b.csv", "--weather", weather))
    pq.write_table(pa.table({"timestamp": ["2019-03-02T09:00:00+10:00"], "speed_kmh": [3.0],
                             "squeal": [0], "site": ["B"]}), tmp_path / "c.parquet")
    assert "c.parquet: row 1: column site: a second site 'B' (a.csv:2 has 'A')" in \
        error_line(run("days", "--passes", "a.csv", "c.parquet", "--weather", weather))
    assert "a.csv:2: column site: a second site 'A' (c.parquet row 1 has 'B')" in \
        error_line(run("days", "--passes", "c.parquet", "a.csv", "--weather", weather))
    two = [write(tmp_path, f"w{i}.csv", f"site,date,rh_percent\n{s},2019-03-0{i},50\n")
           for i, s in ((1, "A"), (2, "B"))]
    plain = write(tmp_path, "p.csv", PASSES)  # no site column
    assert "w2.csv:2: column site: a second site 'B' (w1.csv:2 has 'A')" in error_line(
        run("days", "--passes", plain, "--weather", *two))
    # the weather of another site than the passes name
    assert "w2.csv:2: column site: a second site 'B' (a.csv:2 has 'A')" in error_line(
        run("days", "--passes", "a.csv", "--weather", two[1]))
    status, out, _ = run("days", "--passes", "a.csv", "--weather", two[0])
    assert status == 0 and out.splitlines()[1:] == ["2019-03-01,1,0,50,30"]


def test_several_passes_files_patterns_and_folders_are_one_site(tmp_path, run):
    (tmp_path / "x").mkdir()
    lines = PASSES.splitlines()
    write(tmp_path, "x/a.csv", "\n".join(lines[:3]) + "\n")
    write(tmp_path, "x/b.csv", "\n".join(lines[:1] + lines[3:]) + "\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    want = ["2019-03-01,2,1,50,25", "2019-03-02,1,0,60,40"]
    assert days_of(run("days", "--passes", "x/a.csv", "x/b.csv", "--weather", weather)) == want
    assert days_of(run("days", "--passes", "x/*.csv", "--weather", weather)) == want
    status, out, err = run("days", "--passes", "x", "--weather", weather)
    assert status == 0 and out.splitlines()[1:] == want
    assert any("x/a.csv: 2; x/b.csv: 1" in line for line in err)
    assert "no passes file matches this pattern" in error_line(
        run("days", "--passes", "y/*.csv", "--weather", weather))
    assert "named twice" in error_line(
        run("days", "--passes", "x/a.csv", "x", "--weather", weather))
    write(tmp_path, "x/c.csv", "\n".join(lines[:1] + lines[2:3]) + "\n")  # a row of a.csv
    assert ("x/c.csv:2: equal in every field to x/a.csv line 3: the same pass in two files"
            in error_line(run("days", "--passes", "x", "--weather", weather)))


def test_weather_patterns_are_expanded_and_checked_like_passes(tmp_path, run):
    passes = write(tmp_path, "p.csv", PASSES)
    for i, day in ((1, "2019-03-01,50"), (2, "2019-03-02,60")):
        write(tmp_path, f"w{i}.csv", f"date,rh_percent\n{day}\n")
    assert days_of(run("days", "--passes", passes, "--weather", "w*.csv")) == [
        "2019-03-01,2,1,50,25", "2019-03-02,1,0,60,40"]
    assert "w9*.csv: no weather file matches this pattern" in error_line(
        run("days", "--passes", passes, "--weather", "w9*.csv"))
    assert "--out w2.csv" in error_line(
        run("days", "--passes", passes, "--weather", "w*.csv", "--out", "w2.csv"))
    assert (tmp_path / "w2.csv").read_text() == "date,rh_percent\n2019-03-02,60\n"
    assert "the same weather file as w1.csv" in error_line(
        run("days", "--passes", passes, "--weather", "w1.csv", "w*.csv"))


def test_chance_repeats_of_whole_second_stamps_fit_in_strict_mode(tmp_path, run):
    # Whole-second time stamps of axles 0.45 s apart: pairs of rows coincide by chance.
    rng = np.random.default_rng(3)
    start = np.datetime64("2019-01-01T00:00:00", "s").astype(np.int64)
    trains = np.sort(rng.uniform(0, 86_400 * 120, 900)).astype(np.int64) + start
    stamps, speeds = [], []
    for t in trains:
        v = round(float(rng.normal(38, 9)), 1)
        for k in range(40):
            stamps.append(t + int(k * 0.45))
            speeds.append(max(5.0, v + round(float(rng.normal(0, 0.3)), 1)))
    n = len(stamps)
    humid = rng.uniform(20, 95, 120)
    day = (np.array(stamps) - start) // 86_400
    squeal = rng.random(n) < 0.002 + 0.05 * (humid[day] > 70)
    pq.write_table(pa.table({"timestamp": pa.array(np.array(stamps, np.int64),
                                                   pa.timestamp("s", "UTC")),
                             "speed_kmh": speeds, "squeal": squeal}), tmp_path / "p.parquet")
    dates = np.datetime64("2019-01-01") + np.arange(120)
    write(tmp_path, "w.csv", "date,rh_percent\n" + "".join(
        f"{d},{h:.1f}\n" for d, h in zip(dates, humid, strict=True)))
    status, out, err = run("fit", "--passes", "p.parquet", "--weather", "w.csv", "--tz", "UTC",
                           "--json", "--method", "mle")
    assert status == 0, err
    fit = json.loads(out)
    assert fit["n_passes_read"] == fit["n_passes_used"] == n and fit["n_passes_rejected"] == 0
    assert fit["n_passes_repeated"] > 0


# ------------------------------------------------------------------------------ format files

@pytest.mark.parametrize("text, fragment", [
    ('timestamp = "t"\nspeed = "v"\n', "unknown key 'speed'"),
    ('timestamp = [\n', "not a TOML format file"),
    ('squeal_true = ["Yes"]\n', "squeal_true and squeal_false go together"),
    ('squeal_level_db = "L"\n', "squeal_level_db and squeal_threshold_db go together"),
    ('squeal_level_db = "L"\nsqueal_threshold_db = "ninety"\n', "must be a number of dB"),
    ('tz = "Mars/Olympus"\n', "tz: unknown time zone 'Mars/Olympus'"),
    ('timestamp_format = "dd/mm/yyyy"\n', "timestamp_format must be a strptime layout"),
    ('squeal = "s"\nsqueal_level_db = "L"\nsqueal_threshold_db = 90\n', "not both"),
])
def test_a_bad_passes_format_file_is_one_line_before_any_read(tmp_path, run, text, fragment):
    write(tmp_path, "f.toml", text)
    line = error_line(run("days", "--passes", "missing.csv", "--passes-format", "f.toml",
                          "--weather", "missing.csv"))
    assert "f.toml" in line and fragment in line


def test_a_format_file_that_is_a_fifo_is_refused_without_waiting(tmp_path, run):
    os.mkfifo(tmp_path / "f.toml")
    assert "not a regular file" in error_line(
        run("days", "--passes", "p.csv", "--passes-format", "f.toml", "--weather", "w.csv"))


@pytest.mark.parametrize("extra", [["--by", "site"], ["--sites", "s.csv", "--by", "site"],
                                   ["--engine", "duckdb"]])
def test_a_vendor_network_export_is_refused_with_what_to_do(tmp_path, run, extra):
    (tmp_path / "N" / "site=A").mkdir(parents=True)
    write(tmp_path, "N/site=A/p.csv", "Date,V,S\n2019-03-01,3,No\n")
    write(tmp_path, "f.toml", 'timestamp = "Date"\nspeed_kmh = "V"\nsqueal = "S"\n'
          'squeal_true = ["Yes"]\nsqueal_false = ["No"]\nsite = "Site"\n')
    write(tmp_path, "s.csv", "site,tz\nA,UTC\n")
    line = error_line(run("days", "--passes", "N", "--passes-format", "f.toml", "--weather",
                          write(tmp_path, "w.csv", WEATHER), *extra))
    assert line.endswith("--passes-format reads one site's files; it does not combine with "
                         "--by site, --engine duckdb/dask, --sites or a folder of site=<id> "
                         "folders: read each site's export on its own (a network is read "
                         "from the plain layout, data/README.md section 3)")


def test_a_second_site_under_a_format_file_says_one_site_at_a_time(tmp_path, run):
    write(tmp_path, "all.csv", "Site,Date,V,S\nA,2019-03-01,3,No\nB,2019-03-01,4,Yes\n")
    write(tmp_path, "f.toml", 'timestamp = "Date"\ntimestamp_format = "%Y-%m-%d"\n'
          'speed_kmh = "V"\nsqueal = "S"\nsqueal_true = ["Yes"]\nsqueal_false = ["No"]\n'
          'site = "Site"\n')
    line = error_line(run("days", "--passes", "all.csv", "--passes-format", "f.toml",
                          "--weather", write(tmp_path, "w.csv", WEATHER), "--tz", "UTC"))
    assert "all.csv:3: column Site: a second site 'B' (line 2 has 'A'): a format file's " \
           "layout is read one site at a time: give one site's rows" in line
    assert "--by site" not in line  # which would refuse the format file


def test_squeal_values_and_levels_from_a_format(tmp_path, run):
    write(tmp_path, "p.csv", "When,Speed,Squeal,Level\n2019-03-01 09:00,30,Yes,91\n"
          "2019-03-01 10:00,20,no,89.9\n2019-03-02 09:00,40, NO ,90\n")
    write(tmp_path, "yes.toml", 'timestamp = "When"\ntimestamp_format = "%Y-%m-%d %H:%M"\n'
          'speed_kmh = "Speed"\nsqueal = "Squeal"\nsqueal_true = ["Yes"]\n'
          'squeal_false = ["No"]\n')
    write(tmp_path, "db.toml", 'timestamp = "When"\ntimestamp_format = "%Y-%m-%d %H:%M"\n'
          'speed_kmh = "Speed"\nsqueal_level_db = "Level"\nsqueal_threshold_db = 90\n')
    weather = write(tmp_path, "w.csv", WEATHER)
    base = ["days", "--passes", "p.csv", "--weather", weather, "--tz", "+10:00"]
    assert days_of(run(*base, "--passes-format", "yes.toml")) == [
        "2019-03-01,2,1,50,25", "2019-03-02,1,0,60,40"]
    assert days_of(run(*base, "--passes-format", "db.toml")) == [
        "2019-03-01,2,1,50,25", "2019-03-02,1,1,60,40"]
    write(tmp_path, "p.csv", "When,Speed,Squeal,Level\n2019-03-01 09:00,30,Maybe,91\n")
    assert "p.csv:2: column Squeal: Squeal must be Yes or No, got 'Maybe'" in error_line(
        run(*base, "--passes-format", "yes.toml"))


def test_the_account_counts_rejects_by_reason(tmp_path, run):
    rows = ["2019-03-01T09:00:00+10:00,,0"] * 3 + ["2019-03-01T09:00:00+10:00,0,0"] * 2 + [
        "2019-03-01T09:00:00+10:00,30,maybe"]
    passes = write(tmp_path, "p.csv", PASSES + "\n".join(rows) + "\n")
    weather = write(tmp_path, "w.csv", WEATHER)
    status, _, err = run("days", "--passes", passes, "--weather", weather, "--lenient",
                         "--rejects", "r.csv")
    assert status == 0
    assert ("rejected by reason: speed_kmh is missing: 3; speed_kmh must be > 0: 2; squeal "
            "must be 0, 1, true or false: 1") in "\n".join(err)
    status, out, _ = run("fit", "--passes", passes, "--weather", weather, "--lenient",
                         "--rejects", "r2.csv", "--json")
    if status == 0:
        assert json.loads(out)["rejected_by_reason"] == {
            "speed_kmh is missing": 3, "speed_kmh must be > 0": 2,
            "squeal must be 0, 1, true or false": 1}


# --------------------------------------------------------------------------------- manifest

@pytest.mark.parametrize("kind", ["bad json", "null bytes", "cut short", "folder", "fifo"])
def test_an_unreadable_truth_json_beside_the_inputs_is_an_error(tmp_path, run, kind):
    passes = write(tmp_path, "p.csv", PASSES)
    weather = write(tmp_path, "w.csv", WEATHER)
    truth = tmp_path / "truth.json"
    if kind == "folder":
        truth.mkdir()
    elif kind == "fifo":
        os.mkfifo(truth)
    else:
        truth.write_bytes({"bad json": b"{synthetic: true", "null bytes": b"\x00\x00",
                           "cut short": b'{"synthetic": true, "manifest": {"fi'}[kind])
    line = error_line(run("days", "--passes", passes, "--weather", weather))
    assert "truth.json" in line
    for command in ("fit", "compare", "check-speed"):
        assert "truth.json" in error_line(run(command, "--passes", passes, "--weather",
                                              weather))


# ------------------------------------------------------------------------------ environment

LATIN1 = os.fsdecode(b"caf\xe9")


@pytest.mark.parametrize("which", ["passes csv", "passes parquet", "weather"])
def test_file_names_that_are_not_utf8_are_read(tmp_path, run, which):
    passes, weather = "p.csv", "w.csv"
    write(tmp_path, "p.csv", PASSES)
    write(tmp_path, "w.csv", WEATHER)
    if which == "passes csv":
        passes = f"{LATIN1}.csv"
        (tmp_path / passes).write_text(PASSES + "2019-03-02T10:00:00+10:00,x,0\n")
    elif which == "passes parquet":
        passes = f"{LATIN1}.parquet"
        with open(os.fsencode(tmp_path) + b"/caf\xe9.parquet", "wb") as f:
            pq.write_table(pa.table({"timestamp": ["2019-03-01T09:00:00+10:00"],
                                     "speed_kmh": [30.0], "squeal": [True]}), f)
    else:
        weather = f"{LATIN1}.csv"
        (tmp_path / weather).write_text(WEATHER)
    status, out, err = run("days", "--passes", passes, "--weather", weather, "--lenient",
                           "--rejects", "r.csv")
    assert status == 0, err
    assert out.splitlines()[1].startswith("2019-03-01,")
    if which == "passes csv":
        assert "caf\\xe9.csv,5,speed_kmh" in (tmp_path / "r.csv").read_text(encoding="utf-8")


def test_file_names_that_are_not_utf8_under_the_c_locale(tmp_path):
    (tmp_path / f"{LATIN1}.csv").write_text(PASSES + "2019-03-02T10:00:00+10:00,x,0\n")
    (tmp_path / "w.csv").write_text(WEATHER)
    env = {**os.environ, "LC_ALL": "C"}
    env.pop("PYTHONUTF8", None)
    done = subprocess.run([sys.executable, "-m", "squeal", "days", "--passes",
                           os.fsencode(tmp_path / f"{LATIN1}.csv"), "--weather", "w.csv"],
                          cwd=tmp_path, env=env, capture_output=True, timeout=300)
    err = done.stderr.decode("utf-8", "replace").strip().splitlines()
    assert done.returncode == 2 and len(err) == 1, err
    assert "caf" in err[0] and ".csv:5: column speed_kmh: not a number" in err[0]


def test_a_networks_sub_daily_weather_follows_the_one_rule(tmp_path):
    # site,timestamp,rh_percent: an exact repeat merged, a conflict refused, 101 % read as 100
    from squeal.io import engines

    folder = tmp_path / "passes" / "site=A"
    folder.mkdir(parents=True)
    pq.write_table(pa.table({"timestamp": pa.array([0], pa.timestamp("s", "UTC")),
                             "speed_kmh": [30.0], "squeal": [True]}), folder / "p.parquet")
    readings = "".join(f"A,1970-01-01T{h:02d}:00:00Z,{v}\n"
                       for h, v in ((1, 50), (7, 101), (13, 60), (19, 70)))
    weather = tmp_path / "w.csv"
    weather.write_text("site,timestamp,rh_percent\n" + readings + "A,1970-01-01T13:00:00Z,60\n")
    net = engines.load_network_days(tmp_path / "passes", [weather], tz="UTC")
    assert net.days["rh_percent"].tolist() == [70.0]
    assert net.sites["A"].days["n_passes"].tolist() == [1]
    weather.write_text("site,timestamp,rh_percent\n" + readings + "A,1970-01-01T13:00:00Z,61\n")
    with pytest.raises(InputError, match="w.csv:6: column rh_percent: two readings at"):
        engines.load_network_days(tmp_path / "passes", [weather], tz="UTC")


def test_a_networks_sub_daily_tables_split_at_midnight_utc_keep_every_reading(tmp_path):
    # site,timestamp,rh_percent in two tables cut at 2019-03-01T00:00Z: local day 2019-03-01
    # of a +10:00 site has 10 readings in the first and 14 in the second, 24 together.
    from squeal.io import engines

    folder = tmp_path / "passes" / "site=A"
    folder.mkdir(parents=True)
    stamps = pa.array(np.array(["2019-02-28T02", "2019-03-01T02", "2019-03-02T02"],
                               dtype="datetime64[s]"), pa.timestamp("s", "UTC"))
    pq.write_table(pa.table({"timestamp": stamps, "speed_kmh": [30.0, 31.0, 32.0],
                             "squeal": [False, True, False]}), folder / "p.parquet")
    hours = np.arange(np.datetime64("2019-02-27T00", "h"), np.datetime64("2019-03-03T00", "h"))
    rows = [f"A,{t}:00:00Z,{50 + i % 24}\n" for i, t in enumerate(hours)]
    cut = int(np.flatnonzero(hours == np.datetime64("2019-03-01T00", "h"))[0])
    header = "site,timestamp,rh_percent\n"
    whole, feb, mar = (tmp_path / n for n in ("all.csv", "feb.csv", "mar.csv"))
    whole.write_text(header + "".join(rows))
    feb.write_text(header + "".join(rows[:cut]))
    mar.write_text(header + "".join(rows[cut:]))
    one = engines.load_network_days(tmp_path / "passes", [whole], tz="+10:00")
    two = engines.load_network_days(tmp_path / "passes", [feb, mar], tz="+10:00")
    assert two.days.equals(one.days) and len(two.days) == 3  # was: 2019-03-01 without weather
    low = engines.load_network_days(tmp_path / "passes", [feb, mar], tz="+10:00",
                                    min_readings=1)  # was: "weather files disagree"
    assert low.days["rh_percent"].tolist()[1:] == one.days["rh_percent"].tolist()[1:]
    mar.write_text(header + "A,2019-02-28T23:00:00Z,10\n" + "".join(rows[cut:]))
    with pytest.raises(InputError, match=r"mar.csv:2: column rh_percent: two readings at .* "
                                         r"\(73 on .*feb.csv line 49, 10 here\)"):
        engines.load_network_days(tmp_path / "passes", [feb, mar], tz="+10:00")


@pytest.mark.parametrize("passes, out", [
    ("d", "d/days.csv"), ("d", "d/sub/r.csv"), ("d/*.csv", "d/days.csv"),
    ("d/p*.csv", "d/p-days.csv")])
def test_an_output_a_later_run_would_read_as_passes_is_refused(tmp_path, run, passes, out):
    (tmp_path / "d" / "sub").mkdir(parents=True)
    (tmp_path / "d" / "p.csv").write_text("timestamp,speed_kmh,squeal\n"
                                          "2019-03-01T09:00:00+10:00,30,0\n")
    (tmp_path / "w.csv").write_text("date,rh_percent\n2019-03-01,50\n")
    line = error_line(run("days", "--passes", passes, "--weather", "w.csv", "--out", out))
    assert f"--out {out}" in line and ("inside the passes folder" in line
                                       or "matches the pattern --passes" in line)
    assert sorted(p.name for p in (tmp_path / "d").rglob("*")) == ["p.csv", "sub"]
    status, _, _ = run("days", "--passes", passes, "--weather", "w.csv", "--out", "days.csv")
    assert status == 0


def test_an_output_a_weather_pattern_names_is_refused(run, tmp_path):
    (tmp_path / "p.csv").write_text("timestamp,speed_kmh,squeal\n"
                                    "2019-03-01T09:00:00+10:00,30,0\n")
    (tmp_path / "w1.csv").write_text("date,rh_percent\n2019-03-01,50\n")
    assert "--out w2.csv matches the pattern --weather w*.csv" in error_line(
        run("days", "--passes", "p.csv", "--weather", "w*.csv", "--out", "w2.csv"))


@pytest.mark.parametrize("option", [["--weather-tz", "+10:00"], ["--min-readings", "2"]])
def test_sub_daily_options_with_daily_weather_are_refused_not_ignored(tmp_path, run, option):
    passes = write(tmp_path, "p.csv", PASSES)
    daily = write(tmp_path, "w.csv", WEATHER)
    line = error_line(run("days", "--passes", passes, "--weather", daily, *option))
    assert line.endswith(f"days: {option[0]} acts on sub-daily readings, and the weather "
                         "files hold one value a day: drop it")
    bom_daily = str(Path(__file__).resolve().parents[1] / "fixtures" / "bom_dwo_201907.csv")
    assert option[0] in error_line(run("days", "--passes", passes, "--weather", bom_daily,
                                       *option))
    sub = write(tmp_path, "s.csv", "timestamp,rh_percent\n" + "".join(
        f"2019-03-02T{h:02d}:00:00+10:00,60\n" for h in range(24)))
    status, out, _ = run("days", "--passes", passes, "--weather", daily, sub, *option)
    assert status == 0 and out.splitlines()[1].startswith("2019-03-01,2,1,50,25")


@pytest.mark.parametrize("second", ["N", "M"])
def test_a_network_from_two_passes_paths_is_one_line_naming_what_to_give(tmp_path, run,
                                                                          second):
    for name in ("N", "M"):
        (tmp_path / name / "site=A").mkdir(parents=True)
        pq.write_table(pa.table({"timestamp": pa.array([0], pa.timestamp("s", "UTC")),
                                 "speed_kmh": [30.0], "squeal": [True]}),
                       tmp_path / name / "site=A" / "p.parquet")
    weather = write(tmp_path, "w.csv", "site,date,rh_percent\nA,1970-01-01,50\n")
    line = error_line(run("days", "--passes", "N", "--passes", second, "--weather", weather,
                          "--by", "site"))
    assert line == ("squeal: error: days: --passes names 2 paths; a network is read from "
                    "one: the folder that holds its site=<id> folders, or one file with a "
                    "site column")  # was 'N N: passes file not found'
