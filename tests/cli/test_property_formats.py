"""Property test: vendor layouts through format files, against a plain recomputation.

Hypothesis writes a vendor-style passes file -- ``Date`` dd/mm/yyyy and ``Time`` columns in
Sydney local time (the hour the clocks go back on 7 April 2019 included), Yes/No squeal or a
level in dB, exact repeats, and bad rows of known kinds -- with its format file, and runs
``squeal days`` in-process. For every file: exit 0 or 2, one line on failure, never a
traceback; on exit 0 the day table equals a recomputation from the rows the generator made
valid (each counted on its written date), and strict runs succeed only when every row is
valid.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from squeal import cli

DATES = ["06/04/2019", "07/04/2019", "08/04/2019"]
RH = {"2019-04-06": 40, "2019-04-07": 55, "2019-04-08": 70}
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@dataclass
class Row:
    fields: list
    valid: bool
    date: str = ""
    speed: float = 0.0
    squeal: bool = False


@st.composite
def cases(draw):
    level = draw(st.booleans())
    rows: list[Row] = []
    for _ in range(draw(st.integers(1, 16))):
        if rows and draw(st.integers(0, 5)) == 5:  # an exact repeat: kept
            last = rows[-1]
            rows.append(Row(list(last.fields), last.valid, last.date, last.speed, last.squeal))
            continue
        date = draw(st.sampled_from(DATES))
        hour = draw(st.sampled_from([0, 1, 2, 2, 3, 9, 15, 23]))
        clock = f"{hour:02d}:{draw(st.integers(0, 59)):02d}:{draw(st.integers(0, 59)):02d}"
        speed = round(draw(st.floats(0.1, 120.0, allow_nan=False)), 1)
        squeal = draw(st.booleans())
        if level:
            value = f"{draw(st.floats(90.0, 110.0)) if squeal else draw(st.floats(50, 89.9)):.1f}"
            if value == "90.0" and not squeal:
                value = "89.9"
        else:
            value = draw(st.sampled_from(["Yes", "yes", " YES"] if squeal else ["No", "no"]))
        flaw = draw(st.sampled_from(["none"] * 8 + ["speed", "squeal", "date"]))
        fields = [date, clock, f"{speed}", value]
        if flaw == "speed":
            fields[2] = draw(st.sampled_from(["", "fast", "-3", "0"]))
        elif flaw == "squeal":
            fields[3] = "Maybe" if not level else "loud"
        elif flaw == "date":
            fields[0] = draw(st.sampled_from(["2019-04-07", "31/02/2019", "7/4/19"]))
        iso = f"{date[6:]}-{date[3:5]}-{date[:2]}"
        rows.append(Row(fields, flaw == "none", iso, speed, squeal))
    return level, draw(st.booleans()), rows


def _expected(rows) -> pd.DataFrame:
    good = pd.DataFrame([{"date": r.date, "speed": r.speed, "sq": r.squeal}
                         for r in rows if r.valid], columns=["date", "speed", "sq"])
    out = good.groupby("date").agg(n_passes=("sq", "size"), n_squeal=("sq", "sum"),
                                   mean_speed_kmh=("speed", "mean")).reset_index()
    out["rh_percent"] = out["date"].map(RH).astype(float)
    return out


@SETTINGS
@given(case=cases())
def test_vendor_layouts_through_format_files(tmp_path, monkeypatch, capsys, case):
    level, lenient, rows = case
    monkeypatch.chdir(tmp_path)
    squeal_key = ('squeal_level_db = "Max Level (dB)"\nsqueal_threshold_db = 90\n' if level
                  else 'squeal = "Squeal"\nsqueal_true = ["Yes"]\nsqueal_false = ["No"]\n')
    (tmp_path / "f.toml").write_text(
        'timestamp = ["Date", "Time"]\ntimestamp_format = "%d/%m/%Y %H:%M:%S"\n'
        'tz = "Australia/Sydney"\nspeed_kmh = "Axle Speed (km/h)"\n' + squeal_key)
    header = f"Date,Time,Axle Speed (km/h),{'Max Level (dB)' if level else 'Squeal'}"
    (tmp_path / "p.csv").write_text(header + "\n" + "".join(
        ",".join(r.fields) + "\n" for r in rows))
    (tmp_path / "w.csv").write_text("date,rh_percent\n" + "".join(
        f"{d},{v}\n" for d, v in RH.items()))
    args = ["days", "--passes", "p.csv", "--passes-format", "f.toml", "--weather", "w.csv",
            "--tz", "Australia/Sydney"]
    if lenient:
        args += ["--lenient", "--rejects", "r.csv"]
    status = cli.main(args)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    assert status in (0, 2)
    want = _expected(rows)
    if status == 2:
        assert len(err.strip().splitlines()) == 1, err
        assert want.empty or not (lenient or all(r.valid for r in rows)), err
        return
    if not lenient:
        assert all(r.valid for r in rows)
    got = pd.read_csv(io.StringIO(out), dtype={"date": str})
    assert got["date"].tolist() == want["date"].tolist()
    assert got["n_passes"].tolist() == want["n_passes"].tolist()
    assert got["n_squeal"].tolist() == want["n_squeal"].tolist()
    assert got["rh_percent"].tolist() == want["rh_percent"].tolist()
    assert got["mean_speed_kmh"].to_numpy() == pytest.approx(
        want["mean_speed_kmh"].to_numpy(), rel=1e-5)
