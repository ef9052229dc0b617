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
