"""Property test: ``squeal days`` and ``squeal fit`` on generated files, run as a user would.

Hypothesis writes passes files -- rows valid and invalid in known ways (every offset form,
naive times, bad numbers, absurd speeds, bad squeal words, short rows, exact repeats, quoted
fields with newlines, padded headers and fields), with LF, CRLF or CR line ends, or plain random
bytes -- and a daily weather file, and runs the installed ``squeal`` on them. For every file:

- the exit status is 0 or 2, and stderr never holds a traceback;
- the input files are byte-identical afterwards;
- rows read = used + rejected + on days without weather;
- on exit 0, the day table equals a plain pandas recomputation from the rows the generator
  made valid (and, strict, exit 0 only when every row is valid).

Examples are few (each is a subprocess) and derandomized, so CI runs the same ones every time.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

SQUEAL = Path(sys.executable).with_name("squeal")
TZ = "Australia/Adelaide"  # no daylight-saving change in the generated days (January)
DATES = [f"2019-01-0{d}" for d in range(1, 6)]
OFFSETS = ["Z", "+10", "+1030", "+10:30", "-03", "+05:45", "-0230", ""]  # "" = naive
SETTINGS = settings(max_examples=12, derandomize=True, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck))


@dataclass
class Row:
    fields: list[str]
    valid: bool  # by construction (an exact repeat of a valid row is valid: kept)
    stamp: str = ""
    speed: float = 0.0
    squeal: bool = False


def _stamp_day(stamp: str, tz: str | None) -> str:
    if tz is None:
        return stamp[:10]
    ts = pd.Timestamp(stamp)
    return str(ts.date()) if ts.tzinfo is None else str(ts.tz_convert(tz).date())


@st.composite
def passes_rows(draw, tz):
    rows: list[Row] = []
    note = draw(st.booleans())
    for _ in range(draw(st.integers(1, 14))):
        if rows and draw(st.integers(0, 7)) == 7:  # the same row written twice: kept
            last = rows[-1]
            rows.append(Row(list(last.fields), last.valid, last.stamp, last.speed, last.squeal))
            continue
        date = draw(st.sampled_from(DATES))
        clock = f"{draw(st.integers(9, 17)):02d}:{draw(st.integers(0, 59)):02d}:00"
        offset = draw(st.sampled_from(OFFSETS))
        stamp = f"{date}{draw(st.sampled_from('T '))}{clock}{offset}"
        speed = draw(st.floats(0.1, 250.0, allow_nan=False).map(lambda v: round(v, 2)))
        squeal = draw(st.booleans())
        flaw = draw(st.sampled_from(["none"] * 10 + [
            "stamp", "speed", "negative", "huge", "squeal", "short", "missing"]))
        pad = draw(st.sampled_from(["", " ", "  "]))
        fields = [stamp, f"{pad}{speed}{pad}", draw(st.sampled_from(
            ["1", "true", "TRUE"] if squeal else ["0", "false", "False"]))]
        valid = flaw == "none" and (offset != "" or tz is not None)
        if flaw == "stamp":
            fields[0] = draw(st.sampled_from([f"{date}T{clock}+5", f"{date}T{clock}+10:30:00",
                                              f"{date[:8]}{int(date[8:])}T{clock}", "soon"]))
        elif flaw in ("speed", "negative", "huge", "missing"):
            fields[1] = {"speed": "fast", "negative": f"-{speed}", "huge": "1e308",
                         "missing": ""}[flaw]
        elif flaw == "squeal":
            fields[2] = draw(st.sampled_from(["2", "yes", ""]))
        if draw(st.integers(0, 5)) == 5:
            fields[1] = f'"{fields[1]}"'  # quoted, still one field
        if note:
            fields.append(draw(st.sampled_from(["x", '"a, b"', '"two\nlines"', ""])))
        if flaw == "short":
            fields = fields[:-1]
        rows.append(Row(fields, valid, stamp, speed, squeal))
    return note, rows


@st.composite
def cases(draw):
    tz = draw(st.sampled_from([None, TZ]))
    lenient = draw(st.booleans())
    newline = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    weather_days = draw(st.lists(st.sampled_from(DATES), min_size=1, max_size=5, unique=True))
    rh = {d: draw(st.integers(5, 95)) for d in weather_days}
    if draw(st.integers(0, 7)) == 7:  # not a CSV of passes at all
        return tz, lenient, None, draw(st.binary(max_size=200)), rh
    note, rows = draw(passes_rows(tz))
    names = ["timestamp", "speed_kmh", "squeal"] + (["note"] if note else [])
    pad = draw(st.sampled_from(["", " "]))
    header = ",".join(f"{pad}{n}{pad}" for n in names)
    text = newline.join([header] + [",".join(r.fields) for r in rows]) + newline
    return tz, lenient, rows, text.encode(), rh


def _squeal(args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([str(SQUEAL), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120)


def _digests(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in folder.iterdir() if p.name in ("p.csv", "w.csv")}


def _expected(rows: list[Row], tz, rh: dict) -> pd.DataFrame:
    good = []
    for r in rows:
        if r.valid:
            good.append({"date": _stamp_day(r.stamp, tz), "speed": r.speed, "sq": r.squeal})
    frame = pd.DataFrame(good, columns=["date", "speed", "sq"])
    frame = frame[frame["date"].isin(list(rh))]
    out = frame.groupby("date").agg(n_passes=("sq", "size"), n_squeal=("sq", "sum"),
                                    mean_speed_kmh=("speed", "mean")).reset_index()
    out["rh_percent"] = out["date"].map(rh).astype(float)
    return out[["date", "n_passes", "n_squeal", "rh_percent", "mean_speed_kmh"]]


def _account(stderr: str) -> tuple[int, int, int, int]:
    number = {k: int(re.search(rf"{k}:?\s+([\d,]+)\n", stderr).group(1).replace(",", ""))
              for k in ("passes read", "used", "rejected", "on days without weather")}
    return (number["passes read"], number["used"], number["rejected"],
            number["on days without weather"])


def _run_case(tmp_path, case, command):
    tz, lenient, rows, passes, rh = case
    folder = tmp_path / f"case{len(list(tmp_path.iterdir()))}"
    folder.mkdir()
    (folder / "p.csv").write_bytes(passes)
    (folder / "w.csv").write_text("date, rh_percent\n" + "".join(
        f"{d},{v}\n" for d, v in sorted(rh.items())))
    before = _digests(folder)
    args = [command, "--passes", "p.csv", "--weather", "w.csv"]
    args += ["--tz", tz] if tz else []
    args += ["--lenient", "--rejects", "r.csv"] if lenient else []
    args += ["--out", "d.csv"] if command == "days" else ["--json"]
    result = _squeal(args, folder)
    event(f"{command}: exit {result.returncode}, {'random bytes' if rows is None else 'rows'}, "
          f"{'lenient' if lenient else 'strict'}")
    assert result.returncode in (0, 2), result.stderr
    assert "Traceback" not in result.stderr
    if result.returncode == 2:
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert _digests(folder) == before
    return folder, result, rows, tz, lenient, rh


@SETTINGS
@given(case=cases())
def test_squeal_days_on_generated_files(tmp_path_factory, case):
    folder, result, rows, tz, lenient, rh = _run_case(tmp_path_factory.mktemp("days"), case,
                                                      "days")
    if result.returncode != 0:
        assert not (folder / "d.csv").exists()
        if rows is not None:  # refused only for a bad row (strict) or when nothing is usable
            nothing = _expected(rows, tz, rh).empty
            assert nothing or (not lenient and not all(r.valid for r in rows)), result.stderr
        return
    read, used, rejected, without = _account(result.stderr)
    assert read == used + rejected + without
    got = pd.read_csv(folder / "d.csv", dtype={"date": str})
    if rows is None:
        return
    assert read == len(rows)
    if not lenient:
        assert all(r.valid for r in rows)
    want = _expected(rows, tz, rh)
    assert got["date"].tolist() == want["date"].tolist()
    assert got["n_passes"].tolist() == want["n_passes"].tolist()
    assert got["n_squeal"].tolist() == want["n_squeal"].tolist()
    assert got["rh_percent"].tolist() == want["rh_percent"].tolist()
    pd.testing.assert_series_equal(got["mean_speed_kmh"], want["mean_speed_kmh"],
                                   check_names=False, rtol=1e-5)
    assert used == int(want["n_passes"].sum())


@settings(SETTINGS, max_examples=6)
@given(case=cases())
def test_squeal_fit_on_generated_files(tmp_path_factory, case):
    _, result, rows, tz, lenient, rh = _run_case(tmp_path_factory.mktemp("fit"), case, "fit")
    if result.returncode == 0:
        out = json.loads(result.stdout)
        account = out.get("accounting", out)
        text = json.dumps(account)
        numbers = {k: int(re.search(rf'"{k}": (\d+)', text).group(1))
                   for k in ("n_passes_read", "n_passes_used", "n_passes_rejected",
                             "n_passes_without_weather")}
        assert numbers["n_passes_read"] == (numbers["n_passes_used"]
                                            + numbers["n_passes_rejected"]
                                            + numbers["n_passes_without_weather"])
        if rows is not None:
            assert numbers["n_passes_used"] == int(_expected(rows, tz, rh)["n_passes"].sum())


def test_the_oracle_agrees_with_itself():
    """The recomputation is itself checked on a hand-made file."""
    rows = [Row(["2019-01-01T09:00:00+10", "30", "1"], True, "2019-01-01T09:00:00+10", 30, True),
            Row(["2019-01-01T09:00:00+10", "30", "1"], True, "2019-01-01T09:00:00+10", 30, True),
            Row(["2019-01-02T23:50:00-03", "10", "0"], True, "2019-01-02T23:50:00-03", 10, False)]
    want = _expected(rows, TZ, {"2019-01-01": 50, "2019-01-03": 70})
    assert want.to_csv(index=False) == io.StringIO(
        "date,n_passes,n_squeal,rh_percent,mean_speed_kmh\n2019-01-01,2,2,50.0,30.0\n"
        "2019-01-03,1,0,70.0,10.0\n").getvalue()


# ------------------------------------------------------------------------------------------
# Command lines: generated option sets on one small site, run in-process
# ------------------------------------------------------------------------------------------

def _small_site(folder: Path) -> None:
    rows = ["timestamp,speed_kmh,squeal"]
    weather = ["date,rh_percent"]
    for d in range(24):
        rh = 20 + 3 * ((d * 7) % 24)
        weather.append(f"2019-01-{1 + d:02d},{rh}")
        for k in range(30):
            rows.append(f"2019-01-{1 + d:02d}T{8 + k // 6:02d}:{(k % 6) * 10:02d}:00+10:30,"
                        f"{20 + (5 * k + d) % 37},{int(k < 1 + rh // 15)}")
    (folder / "p.csv").write_text("\n".join(rows) + "\n")
    (folder / "w.csv").write_text("\n".join(weather) + "\n")
    (folder / "earlier.csv").write_text("an earlier output\n")


#: Option groups a user might type, each a list of argv words (several per option).
OPTION_POOL = {
    "days": [["--tz", "Australia/Adelaide"], ["--tz", "localtime"], ["--lenient"],
             ["--lenient", "--rejects", "r.parquet"],
             ["--rejects", "r.csv"], ["--rejects", "r.txt"], ["--rejects", "earlier.csv"],
             ["--out", "d.parquet"], ["--out", "D.CSV.GZ"], ["--out", "d.json"],
             ["--out", "w.csv"], ["--sites", "s.csv"], ["--by", "site"],
             ["--engine", "pandas"], ["--rh-at", "rail"], ["--rail-offset-c", "-2e0"],
             ["--rail-sun-hours", "6", "18"], ["--max-speed-kmh", "1e2"]],
    "fit": [["--tz", "Australia/Adelaide"], ["--tz", "localtime"], ["--lenient"],
            ["--lenient", "--rejects", "r.csv.gz"],
            ["--rejects", "r.csv"], ["--rejects", "earlier.csv"], ["--method", "mle"],
            ["--mu1", "-2.2e-3"], ["--mu1", "0"], ["--bin-width", "99"], ["--bin-width", "20"],
            ["--interval", "days"], ["--holdout-from", "2019-01-16"], ["--by", "site"],
            ["--sites", "s.csv"], ["--plot", "f.png"], ["--plot", "f.pgf"], ["--json"]],
}


@st.composite
def command_lines(draw):
    command = draw(st.sampled_from(sorted(OPTION_POOL)))
    groups = draw(st.lists(st.sampled_from(OPTION_POOL[command]), max_size=5))
    if groups and draw(st.integers(0, 5)) == 5:
        groups.append(groups[0])  # an option typed twice
    order = draw(st.permutations(range(len(groups))))
    return command, groups, [groups[k] for k in order]


def _in_process(folder: Path, argv: list[str]):
    import contextlib
    import os

    from squeal import cli

    out, err = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = cli.main(argv)
    finally:
        os.chdir(cwd)
    return status, out.getvalue(), err.getvalue()


def _all_digests(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()
            if p.is_file()}


@settings(SETTINGS, max_examples=30)
@given(line=command_lines())
def test_generated_command_lines(tmp_path_factory, line):
    """Every generated command line: exit 0 or 2; on 2 one line and every file as it was; on 0
    only the outputs it names changed; the order of the options changes nothing; and a refusal
    about the options is the same whether or not the input files exist (it came before any
    file was read)."""
    command, groups, shuffled = line
    folder = tmp_path_factory.mktemp("line")
    _small_site(folder)
    words = [w for g in groups for w in g]
    before = _all_digests(folder)
    status, out, err = _in_process(folder, [command, "--passes", "p.csv", "--weather", "w.csv",
                                            *words])
    event(f"{command}: exit {status}")
    assert status in (0, 2) and "Traceback" not in err
    after = _all_digests(folder)
    if status == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("squeal: error: ")
        assert after == before
    else:
        named = {w for g in groups for w in g[1:] if "." in w}
        assert {k for k in after if before.get(k) != after[k]} <= named
        for name in named & set(after):  # each table output is what its name says
            head = (folder / name).read_bytes()[:4]
            if name.lower().endswith(".parquet"):
                assert head == b"PAR1"
            elif name.lower().endswith(".gz"):
                assert head[:2] == b"\x1f\x8b"
            elif name.lower().endswith(".png"):
                assert head == b"\x89PNG"
    # the same options in another order: the same outcome
    for name in set(after) - set(before):
        (folder / name).unlink()
    again = _in_process(folder, [command, "--passes", "p.csv", "--weather", "w.csv",
                                 *[w for g in shuffled for w in g]])
    if sorted(map(tuple, groups)) == sorted(map(tuple, shuffled)) and len(
            {tuple(g) for g in groups}) == len(groups):
        assert again[0] == status
        assert again[0] != 0 or again[1] == out
    # an option refusal does not depend on the files
    if status == 2 and "p.csv" not in err and "w.csv" not in err:
        missing = _in_process(folder, [command, "--passes", "nowhere.csv", "--weather",
                                       "nowhere-w.csv", *words])
        if "nowhere" not in missing[2]:
            assert missing[2] == err, (missing[2], err)
