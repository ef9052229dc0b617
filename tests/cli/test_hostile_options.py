"""A hostile user's command lines and output targets, by family: each gives the numbers its input
implies, or one line on stderr with exit status 2 -- and a refused run changes no input and no
earlier output (every file of the folder is hashed before and after).

Families: options given twice; options a mode would ignore; each help lists what its command
takes; machine-dependent zones; negative numbers in scientific notation; output formats by
name; the rejects file of a failed run; plot formats; library warnings; unidentifiable fits.
The stream (closed, full) and signal families run the installed script: test_exit.py.
"""

from __future__ import annotations

import gzip
import hashlib
import io
import json
from pathlib import Path

import pandas as pd
import pytest
from cli_runner import help_text

from squeal import cli
from squeal.cli import output, validate

# A small site: 30 days, 40 passes a day, humidity 20-92.5 %RH, squeal rising with it.
DAYS = pd.date_range("2019-03-01", periods=30)
RH = [20 + 2.5 * ((d * 7) % 30) for d in range(30)]


def site_rows(squeal_of=lambda d, k: int(k < 1 + RH[d] // 12)) -> str:
    rows = ["timestamp,speed_kmh,squeal"]
    for d, day in enumerate(DAYS):
        for k in range(40):
            rows.append(f"{day:%Y-%m-%d}T{6 + k // 4:02d}:{(k % 4) * 15:02d}:00+10:30,"
                        f"{20 + (7 * k + d) % 41},{squeal_of(d, k)}")
    return "\n".join(rows) + "\n"


WEATHER = "date,rh_percent\n" + "".join(f"{d:%Y-%m-%d},{h}\n"
                                        for d, h in zip(DAYS, RH, strict=True))
EARLIER = "an earlier output that a failed run must leave as it was\n"


def digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def site(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.csv").write_text(site_rows())
    (tmp_path / "w.csv").write_text(WEATHER)
    (tmp_path / "earlier.csv").write_text(EARLIER)
    return tmp_path


@pytest.fixture
def run(site, capsys):
    """``run(*args)`` -> (status, stdout, stderr lines); a refused run (status 2) must have
    left every file of the folder as it was and said one line."""

    def go(*args, changes=()):
        before = digests(site)
        status = cli.main([str(a) for a in args])
        out, err = capsys.readouterr()
        lines = err.strip().splitlines()
        assert "Traceback" not in err
        after = digests(site)
        if status == 2:
            assert len(lines) == 1 and lines[0].startswith("squeal: error: "), lines
            assert after == before, "a refused run changed a file"
        else:
            changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
            assert changed <= set(changes), changed
        return status, out, lines

    return go


def refused(result) -> str:
    status, _, lines = result
    assert status == 2, lines
    return lines[0]


SITE = ("--passes", "p.csv", "--weather", "w.csv")


# ------------------------------------------------------------------------------------------
# Options given twice: refused unless they accumulate
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("command, extra", [
    ("days", ["--tz", "Australia/Adelaide", "--tz", "UTC"]),
    ("days", ["--out", "a.csv", "--out", "b.csv"]),
    ("days", ["--lenient", "--lenient", "--rejects", "r.csv"]),
    ("fit", ["--method", "bins", "--method", "mle"]),
    ("fit", ["--mu1", "-0.002", "--mu1", "-0.003"]),
    ("compare", ["--bin-width", "10", "--bin-width", "20"]),
    ("check-speed", ["--json", "--json"]),
])
def test_an_option_given_twice_is_refused(run, command, extra):
    line = refused(run(command, *SITE, *extra))
    assert "given twice" in line and f"{command}: argument {extra[0]}" in line


def test_passes_given_twice_read_both_files_as_one_site(run, site):
    rows = site_rows().splitlines(True)
    (site / "p1.csv").write_text("".join(rows[:601]))  # the first 15 days
    (site / "p2.csv").write_text(rows[0] + "".join(rows[601:]))
    whole = run("days", *SITE)
    once = run("days", "--passes", "p1.csv", "p2.csv", "--weather", "w.csv")
    twice = run("days", "--passes", "p1.csv", "--passes", "p2.csv", "--weather", "w.csv")
    assert whole[0] == once[0] == twice[0] == 0
    assert whole[1] == once[1] == twice[1] and len(whole[1].splitlines()) == 31
    line = refused(run("days", "--passes", "p.csv", "--passes", "p.csv", "--weather", "w.csv"))
    assert "the same passes file as p.csv (named twice)" in line


def test_weather_given_twice_reads_both_files(run, site):
    first, second = WEATHER.splitlines(True)[:16], WEATHER.splitlines(True)[16:]
    (site / "w1.csv").write_text("".join(first))
    (site / "w2.csv").write_text("date,rh_percent\n" + "".join(second))
    once = run("days", "--passes", "p.csv", "--weather", "w1.csv", "w2.csv")
    twice = run("days", "--passes", "p.csv", "--weather", "w1.csv", "--weather", "w2.csv")
    whole = run("days", *SITE)
    assert once[0] == twice[0] == whole[0] == 0
    assert once[1] == twice[1] == whole[1]
    assert len(whole[1].splitlines()) == 31


def test_rh_accumulates_in_predict(run):
    status, out, _ = run("predict", "--rh", "10", "--rh", "50", "90", "--json")
    assert status == 0 and json.loads(out)["rh_percent"] == [10.0, 50.0, 90.0]


# ------------------------------------------------------------------------------------------
# Options the chosen mode would ignore, and options that contradict each other: refused
# before any file is read (the inputs named here do not exist)
# ------------------------------------------------------------------------------------------

MISSING = ("--passes", "missing.csv", "--weather", "missing-w.csv")


@pytest.mark.parametrize("command, extra, fragment", [
    ("days", ["--sites", "s.csv"], "--sites needs --by site"),
    ("fit", ["--sites", "s.csv"], "--sites needs --by site"),
    ("fit", ["--by", "site", "--holdout-from", "2019-03-20"],
     "--holdout-from fits and scores one site's files"),
    ("fit", ["--engine", "duckdb", "--holdout-from", "2019-03-20"],
     "--holdout-from fits and scores one site's files"),
    ("days", ["--scheduler", "tcp://127.0.0.1:1"], "--scheduler needs --engine dask"),
    ("fit", ["--workers", "2"], "--workers needs --engine dask"),
    ("days", ["--engine", "dask", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
     "--scheduler does not combine with --workers"),
    ("days", ["--rh-at", "rail", "--rail-offset-c", "5", "--rail-sun-hours", "6", "18"],
     "--rail-offset-c is a constant rail offset"),
    ("days", ["--rail-sun-hours", "6", "18"], "--rail-sun-hours needs --rh-at rail"),
    ("days", ["--rh-at", "rail", "--rail-day-excess-c", "10", "--rail-night-deficit-c", "2",
              "--by", "site"], "--rh-at rail reads one site's BoM half-hourly files"),
    ("days", ["--rejects", "r.csv"], "--rejects needs --lenient"),
    ("compare", ["--lenient"], "--lenient needs --rejects"),
    ("check-speed", ["--alpha", "1.19"], "--alpha needs --beta"),
    ("check-speed", ["--beta", "-1.2"], "--beta needs --alpha"),
])
def test_an_option_its_mode_ignores_is_refused_before_reading(run, command, extra, fragment):
    line = refused(run(command, *MISSING, *extra))
    assert f"squeal: error: {command}: {fragment}" in line
    assert "missing" not in line  # no file was opened


@pytest.mark.parametrize("extra, fragment", [
    (["--sites", "2", "--format", "csv"], "--format csv does not combine with --sites"),
    (["--sites", "2", "--weather", "half-hourly"],
     "--weather half-hourly does not combine with --sites"),
])
def test_simulate_refuses_what_a_network_campaign_would_ignore(run, extra, fragment):
    assert fragment in refused(run("simulate", "--out", "N", *extra))


def test_the_pooled_fit_honours_interval(tmp_path):
    from squeal.analysis import network_analysis
    from squeal.io import engines
    from squeal.studies import network

    network.simulate_network(tmp_path / "N", n_sites=2, seed=3, n_days=200)
    net = engines.load_network_days(tmp_path / "N" / "passes", [tmp_path / "N" / "weather.csv"],
                                    sites_path=tmp_path / "N" / "sites.csv", engine="pandas")
    for interval in ("days", "month"):
        fit = network_analysis.analyse_network(net, processes=1, interval=interval)
        assert fit.pooled.interval == interval


# ------------------------------------------------------------------------------------------
# Each help lists what its command takes
# ------------------------------------------------------------------------------------------

NETWORK_OPTIONS = ("--by", "--sites", "--engine", "--scheduler", "--workers")


@pytest.mark.parametrize("command, has_network", [
    ("days", True), ("fit", True), ("report", True), ("compare", False),
    ("check-speed", False)])
def test_each_help_lists_only_what_its_command_takes(run, command, has_network):
    text = help_text(command)
    assert "--passes" in text
    assert all((o in text) == has_network for o in NETWORK_OPTIONS), text
    if not has_network:
        line = refused(run(command, *MISSING, "--engine", "duckdb"))
        assert f"{command}: unrecognized arguments: --engine duckdb" in line


def test_every_rule_names_an_option_of_its_command():
    parser = cli.build_parser()
    commands = parser._subparsers._group_actions[0].choices  # noqa: SLF001
    for command, rules in validate.RULES.items():
        dests = {a.dest for a in commands[command]._actions}  # noqa: SLF001
        assert {r.option for r in rules} <= dests, command


# ------------------------------------------------------------------------------------------
# Machine-dependent zones; negative numbers in scientific notation
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("zone, fragment", [
    ("localtime", "a zone that depends on the machine 'localtime'"),
    ("posix/Australia/Adelaide", "try 'Australia/Adelaide'"),
    ("Mars/Olympus", "unknown time zone"),
])
def test_a_zone_that_is_not_an_iana_name_is_refused_up_front(run, zone, fragment):
    line = refused(run("days", *MISSING, "--tz", zone))
    assert fragment in line and "missing" not in line


def test_a_negative_slope_in_scientific_notation_is_the_same_number(run):
    plain = run("fit", *SITE, "--mu1", "-0.0022", "--json")
    scientific = run("fit", *SITE, "--mu1", "-2.2e-3", "--json")
    upper = run("fit", *SITE, "--mu1", "-2.2E-03", "--json")
    assert plain[0] == scientific[0] == upper[0] == 0
    assert json.loads(plain[1])["beta"] == json.loads(scientific[1])["beta"] \
        == json.loads(upper[1])["beta"]


@pytest.mark.parametrize("args, fragment", [
    (["predict", "--rh", "50", "--alpha", "-1e0", "--json"], None),
    (["predict", "--rh", "-1e-3"], "relative humidity must be within 0-100 %, got -1e-3"),
    (["predict", "--rh", "50", "--beta", "-inf"], "not a finite number: '-inf'"),
    (["days", *MISSING, "--rh-at", "rail", "--rail-offset-c", "-5e1"],
     "--rail-offset-c must be within -30 to 40 degC, got -50"),
])
def test_negative_numbers_are_values_wherever_they_are_valid(run, args, fragment):
    result = run(*args)
    if fragment is None:
        assert result[0] == 0 and json.loads(result[1])["p_squeal"]
    else:
        assert fragment in refused(result)


def test_a_wide_bin_width_is_never_told_to_widen(run):
    line = refused(run("fit", *SITE, "--bin-width", "99"))
    assert "wider" not in line and "--bin-width 25 would give enough" in line


# ------------------------------------------------------------------------------------------
# Output formats by name, every output
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, kind", [
    ("d.csv", "csv"), ("D.CSV", "csv"), ("d.csv.gz", "gz"), ("d.CSV.GZ", "gz"),
    ("d.parquet", "parquet"), ("d.PARQUET", "parquet")])
def test_the_day_table_is_the_format_its_name_says(run, site, name, kind):
    status, csv_text, _ = run("days", *SITE)
    assert status == 0
    assert run("days", *SITE, "--out", name, changes={name})[0] == 0
    data = (site / name).read_bytes()
    if kind == "csv":
        assert data.decode() == csv_text
    elif kind == "gz":
        assert data[:2] == b"\x1f\x8b" and gzip.decompress(data).decode() == csv_text
        assert run("days", *SITE, "--out", name, changes={name})[0] == 0
        assert (site / name).read_bytes() == data  # no time stamp in the header
    else:
        assert data[:4] == b"PAR1"
        got = pd.read_parquet(io.BytesIO(data))
        want = pd.read_csv(io.StringIO(csv_text))
        assert got["date"].astype(str).tolist() == want["date"].tolist()
        assert got["n_passes"].tolist() == want["n_passes"].tolist()
        assert got["n_squeal"].tolist() == want["n_squeal"].tolist()
        pd.testing.assert_series_equal(got["rh_percent"], want["rh_percent"].astype(float))


@pytest.mark.parametrize("option", ["--out", "--rejects"])
@pytest.mark.parametrize("name", ["d.txt", "d.json", "d", "d.csv.bz2", ".csv"])
def test_a_table_output_without_a_table_name_is_refused(run, option, name):
    extra = ["--lenient", "--rejects", name] if option == "--rejects" else ["--out", name]
    line = refused(run("days", *SITE, *extra))
    assert f"days: {option} {name}: name the file .csv, .csv.gz or .parquet" in line


def test_the_rejects_file_is_the_format_its_name_says(run, site):
    (site / "p.csv").write_text(site_rows() + "2019-03-02T12:00:00+10:30,fast,0\n")
    assert run("days", *SITE, "--lenient", "--rejects", "r.parquet", changes={"r.parquet"})[0] == 0
    assert run("days", *SITE, "--lenient", "--rejects", "r.csv.gz", changes={"r.csv.gz"})[0] == 0
    rejects = pd.read_parquet(site / "r.parquet")
    assert rejects["reason"].tolist() == ["not a number: 'fast'"]
    assert gzip.decompress((site / "r.csv.gz").read_bytes()).decode().startswith(
        "file,line,column,reason,value\n")


# ------------------------------------------------------------------------------------------
# The rejects file: written only by a run that succeeds
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["days", "fit", "compare", "check-speed"])
def test_a_failed_run_leaves_an_earlier_rejects_file_as_it_was(run, site, command):
    (site / "p.csv").write_text(site_rows() + "2019-03-02T12:00:00+10:30,fast,0\n")
    (site / "far.csv").write_text("date,rh_percent\n2030-01-01,50\n")  # no day in common
    line = refused(run(command, "--passes", "p.csv", "--weather", "far.csv", "--lenient",
                       "--rejects", "earlier.csv"))
    assert "no pass falls on a day with weather" in line
    assert (site / "earlier.csv").read_text() == EARLIER


def test_a_failed_fit_leaves_an_earlier_rejects_file_as_it_was(run, site):
    (site / "p.csv").write_text(site_rows(lambda d, k: 0) + "2019-03-02T12:00:00+10:30,x,0\n")
    line = refused(run("fit", *SITE, "--lenient", "--rejects", "earlier.csv"))
    assert "no squeal events" in line


# ------------------------------------------------------------------------------------------
# Plot formats
# ------------------------------------------------------------------------------------------

MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml", "jpg": b"\xff\xd8",
         "jpeg": b"\xff\xd8", "ps": b"%!PS", "eps": b"%!PS", "tif": b"II", "tiff": b"II",
         "webp": b"RIFF", "svgz": b"\x1f\x8b"}


def test_every_plot_format_squeal_names_is_written(run, site):
    assert set(MAGIC) == set(output.PLOT_FORMATS)
    for fmt in output.PLOT_FORMATS:
        assert run("fit", *SITE, "--plot", f"f.{fmt}", changes={f"f.{fmt}"})[0] == 0, fmt
        assert (site / f"f.{fmt}").read_bytes().startswith(MAGIC[fmt]), fmt


@pytest.mark.parametrize("name", ["a.pgf", "a.raw", "a.rgba", "a", "a.txt"])
def test_other_plot_names_are_one_line_before_reading(run, name):
    line = refused(run("fit", *MISSING, "--plot", name))
    assert f"--plot {name}: " in line and "missing" not in line


# ------------------------------------------------------------------------------------------
# Library warnings: folded into the one line
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("args, fragment", [
    (["compare", *SITE, "--holdout-from", "2019-03-02"], "the days before 2019-03-02"),
    (["compare", "--passes", "one-day.csv", "--weather", "w.csv"], "of the 40 passes"),
    (["check-speed", "--passes", "quiet.csv", "--weather", "w.csv", "--alpha", "1",
      "--beta", "-1"], "the speed check needs both squealing and quiet passes"),
])
def test_fits_that_statsmodels_warned_about_are_one_line(run, site, args, fragment):
    (site / "one-day.csv").write_text("\n".join(site_rows().splitlines()[:41]) + "\n")
    (site / "quiet.csv").write_text(site_rows(lambda d, k: 0))
    assert fragment in refused(run(*args))


def test_a_warning_is_folded_into_the_error_line(run, monkeypatch):
    import warnings

    from squeal.cli import predict
    from squeal.errors import SquealError

    def warn_then_fail(args):
        warnings.warn("The design matrix is rank-deficient.\n  wls_results = ...",
                      UserWarning, stacklevel=1)
        raise SquealError("no fit")

    monkeypatch.setattr(predict, "run_predict", warn_then_fail)
    line = refused(run("predict", "--rh", "50"))
    assert line.startswith("squeal: error: no fit (the numerical library warned: ")
    assert "UserWarning: The design matrix is rank-deficient. wls_results = ..." in line


# ------------------------------------------------------------------------------------------
# Unidentifiable fits: one line that says why, never a number
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("squeal_of, fragment", [
    (lambda d, k: 0, "no squeal events in 1200 passes"),
    (lambda d, k: 1, "every one of the 1200 passes squealed"),
    (lambda d, k: int(d == 3 and k == 0), "only 1 of the 1,200 passes squealed"),
    (lambda d, k: int(RH[d] >= 90 and k < 6), "with both squealing and quiet passes"),
])
@pytest.mark.parametrize("command", ["fit", "compare"])
def test_unidentifiable_data_are_refused_by_every_fit(run, site, squeal_of, fragment, command):
    (site / "p.csv").write_text(site_rows(squeal_of))
    for method in (["--method", "mle"], []) if command == "fit" else ([],):
        line = refused(run(command, *SITE, *method))
        assert fragment in line and "nan" not in line


def test_a_network_none_of_whose_sites_can_be_fitted_is_one_line(run, site):
    (site / "p.csv").write_text(site_rows(lambda d, k: 0))
    line = refused(run("fit", *SITE, "--by", "site", "--json"))
    assert "fit: no site could be fitted (site site: no squeal events in 1200 passes" in line


def test_compare_never_prints_nan(run):
    status, out, _ = run("compare", *SITE)
    assert status == 0 and "nan" not in out.lower()
    status, out, _ = run("compare", *SITE, "--json")
    assert status == 0 and "NaN" not in out and json.loads(out)["models"]
