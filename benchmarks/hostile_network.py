"""A hostile user's bad and odd inputs through the NETWORK paths of ``squeal``.

Each case builds a fresh copy of a small synthetic network (3 sites, 3 zones, no truth.json
unless the case puts one back: a user's own network has none), damages or twists it, and runs
``squeal`` as a subprocess through every engine it applies to. Per case and engine it records:
exit status, number of stderr lines, whether a traceback appeared, every file of the workspace
whose bytes changed or that appeared (inputs and an earlier output must be byte-identical after
a refused run; after a successful one only the declared outputs may change), the time taken,
and whether the engines agree (same exit status; on a refusal the same message; on success the
same day table -- counts exactly, means to 1e-9 relative -- the same rejects file and the same
report). A case FAILS when any of these is violated, or when its expectation (``ok``: exit 0;
``refuse``: exit 2 with one line) is not met.

    .venv/bin/python benchmarks/hostile_network.py [--only NAME-SUBSTRING] [--csv FILE]

Dask runs on one shared local cluster (a scheduler and 2 worker processes on 127.0.0.1,
started and stopped here, reached with ``--scheduler``), except the cases that test
``--workers`` and the signal cases, which start their own local clusters; after the run no
``dask``/``distributed`` process of ours may be left (checked with psutil).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import psutil
import pyarrow as pa
import pyarrow.compute  # noqa: F401 (pa.compute)
import pyarrow.parquet as pq

BIN = Path(sys.executable).parent
SQUEAL = BIN / "squeal"
ENGINES = ("pandas", "duckdb", "dask")
N_DAYS = 40  # 2017-01-01 .. 2017-02-09
TIMEOUT_S = 120


# --------------------------------------------------------------------------------------------
# The workspace: WS/N (the network), WS/out/days.csv (an earlier output)
# --------------------------------------------------------------------------------------------

EARLIER = "an earlier output that a failed run must leave as it was\n"


def make_base(root: Path, n_days: int = N_DAYS, name: str = "base") -> Path:
    from squeal.studies import network

    base = root / name
    network.simulate_network(base / "N", n_sites=3, seed=5, n_days=n_days)
    (base / "N" / "truth.json").rename(base / "truth.json.saved")
    (base / "out").mkdir()
    (base / "out" / "days.csv").write_text(EARLIER)
    return base


def part(ws: Path, site: str = "S01") -> Path:
    (path,) = (ws / "N" / "passes" / f"site={site}").rglob("*.parquet")
    return path


def days_args(ws: Path, *extra, out="out/days.csv", weather=None, sites="N/sites.csv",
              passes="N/passes", command="days") -> list[str]:
    args = [command, "--passes", str(ws / passes)]
    args += ["--weather", *(str(ws / w) for w in (weather or ["N/weather.csv"]))]
    if sites is not None:
        args += ["--sites", str(ws / sites)]
    args += ["--by", "site"]
    if out is not None and command == "days":
        args += ["--out", str(ws / out)]
    return args + [str(a) for a in extra]


def fit_args(ws: Path, *extra, **kw) -> list[str]:
    return days_args(ws, "--json", *extra, out=None, command="fit", **kw)


def set_column(path: Path, column: str, values, type_=None) -> None:
    table = pq.read_table(path)
    type_ = type_ or table.schema.field(column).type
    arr = pa.array(values, type_)
    if column in table.column_names:
        table = table.set_column(table.schema.get_field_index(column), column, arr)
    else:
        table = table.append_column(column, arr)
    pq.write_table(table, path)


def edit_row(path: Path, column: str, row: int, value) -> None:
    values = pq.read_table(path)[column].to_pylist()
    values[row] = value
    set_column(path, column, values)


def write_text(path: Path, text: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def sites_text(ws: Path) -> str:
    return (ws / "N" / "sites.csv").read_text()


def weather_folder(ws: Path) -> Path:
    """WS/W: one site=<id>/weather.csv (date,rh_percent) per site, from the network's table."""
    w = pd.read_csv(ws / "N" / "weather.csv")
    for site, rows in w.groupby("site"):
        folder = ws / "W" / f"site={site}"
        folder.mkdir(parents=True)
        rows[["date", "rh_percent"]].to_csv(folder / "weather.csv", index=False)
    return ws / "W"


def bom_daily(dates, rh9, rh3) -> bytes:
    """A BoM Daily Weather Observations file (layout only; invented values)."""
    head = ('"Daily Weather Observations for Nowhere, South Australia"\r\n'
            '"Prepared at 13:00 UTC on 1 March 2017"\r\n\r\n'
            ',"Date","Minimum temperature (°C)","Maximum temperature (°C)",'
            '"9am relative humidity (%)","3pm relative humidity (%)"\r\n')
    rows = "".join(f',{d},10.0,20.0,{a},{b}\r\n' for d, a, b in zip(dates, rh9, rh3, strict=True))
    return (head + rows).encode("cp1252")


# --------------------------------------------------------------------------------------------
# Cases
# --------------------------------------------------------------------------------------------

@dataclass
class Case:
    name: str
    kind: str
    setup: Callable[[Path], list[str]]
    expect: str = "any"  # ok | refuse | any
    engines: tuple[str, ...] = ENGINES
    outputs: tuple[str, ...] = ("out/days.csv",)  # may change on success
    engine_args: bool = True  # add --engine E (and the shared scheduler for dask)
    compare: bool = True  # engines must agree
    note: str = ""


CASES: list[Case] = []


def case(name, kind, **kw):
    def wrap(fn):
        CASES.append(Case(name, kind, fn, **kw))
        return fn
    return wrap


# --- the normal path, as a reference ---------------------------------------------------------

case("normal days csv", "normal", expect="ok")(lambda ws: days_args(ws))
case("normal days parquet", "normal", expect="ok", outputs=("out/days.parquet",))(
    lambda ws: days_args(ws, out="out/days.parquet"))
case("normal fit json", "normal", expect="ok", outputs=())(lambda ws: fit_args(ws))
case("normal lenient rejects", "normal", expect="ok",
     outputs=("out/days.csv", "out/rej.csv"))(
    lambda ws: days_args(ws, "--lenient", "--rejects", ws / "out/rej.csv"))


# --- outputs against inputs -------------------------------------------------------------------

for _name, _target in (("weather.csv", "N/weather.csv"), ("sites.csv", "N/sites.csv")):
    case(f"--out = {_name}", "output clash", expect="refuse")(
        lambda ws, t=_target: days_args(ws, out=t))
case("--out = a passes parquet", "output clash", expect="refuse")(
    lambda ws: days_args(ws, out=str(part(ws).relative_to(ws))))
case("--out inside --passes (new .parquet)", "output clash", expect="refuse")(
    lambda ws: days_args(ws, out="N/passes/days.parquet"))
case("--out inside --passes via ..", "output clash", expect="refuse")(
    lambda ws: days_args(ws, out="N/passes/site=S01/../days.parquet"))
case("--rejects inside --passes", "output clash", expect="refuse")(
    lambda ws: days_args(ws, "--lenient", "--rejects", ws / "N/passes/site=S02/rej.parquet"))
case("--rejects = --out", "output clash", expect="refuse")(
    lambda ws: days_args(ws, "--lenient", "--rejects", ws / "out/days.csv"))
case("--rejects = weather.csv", "output clash", expect="refuse")(
    lambda ws: days_args(ws, "--lenient", "--rejects", ws / "N/weather.csv"))
case("fit --rejects = sites.csv", "output clash", expect="refuse", outputs=())(
    lambda ws: fit_args(ws, "--lenient", "--rejects", ws / "N/sites.csv"))


@case("--out symlink to weather.csv", "output clash", expect="refuse")
def _(ws):
    os.symlink(ws / "N/weather.csv", ws / "out/link.csv")
    return days_args(ws, out="out/link.csv")


@case("--out hard link to a passes file", "output clash", expect="refuse")
def _(ws):
    os.link(part(ws, "S02"), ws / "out/hard.parquet")
    return days_args(ws, out="out/hard.parquet")


@case("--passes via symlink, --out inside the real folder", "output clash", expect="refuse")
def _(ws):
    os.symlink(ws / "N/passes", ws / "plink")
    return days_args(ws, passes="plink", out="N/passes/days.parquet")


@case("--out inside a --weather folder", "output clash", expect="refuse",
      outputs=("W/site=S01/days.csv",))
def _(ws):
    weather_folder(ws)
    return days_args(ws, weather=["W"], out="W/site=S01/days.csv")


@case("--rejects inside a --weather folder", "output clash", expect="refuse",
      outputs=("out/days.csv", "W/site=S02/rej.csv"))
def _(ws):
    weather_folder(ws)
    return days_args(ws, "--lenient", "--rejects", ws / "W/site=S02/rej.csv", weather=["W"])


case("--out is a folder", "output clash", expect="refuse")(lambda ws: days_args(ws, out="out"))
case("--out in a missing folder", "output", expect="any",
     outputs=("nowhere/days.csv",))(lambda ws: days_args(ws, out="nowhere/days.csv"))


# --- sites.csv -------------------------------------------------------------------------------

def _sites(text: str | bytes, expect="refuse", note=""):
    def setup(ws):
        write_text(ws / "N/sites.csv", text)
        return days_args(ws)
    return setup


for _name, _text, _expect in (
        ("duplicate id", "site,tz\nS01,Australia/Adelaide\nS02,Australia/Brisbane\n"
         "S03,Australia/Perth\nS01,Australia/Perth\n", "refuse"),
        ("id with a space", "site,tz\nS 01,Australia/Adelaide\n", "refuse"),
        ("id with /", "site,tz\nS01/x,Australia/Adelaide\n", "refuse"),
        ("id ..", "site,tz\n..,Australia/Adelaide\n", "refuse"),
        ("empty id", "site,tz\n,Australia/Adelaide\n", "refuse"),
        ("unknown zone", "site,tz\nS01,Mars/Olympus\n", "refuse"),
        ("posix/ zone", "site,tz\nS01,posix/Australia/Adelaide\nS02,Australia/Brisbane\n"
         "S03,Australia/Perth\n", "refuse"),
        ("empty zone", "site,tz\nS01,\n", "refuse"),
        ("zone ../../etc", "site,tz\nS01,../../../etc/passwd\n", "refuse"),
        ("no tz column", "site,zone\nS01,Australia/Adelaide\n", "refuse"),
        ("empty file", "", "refuse"),
        ("header only", "site,tz\n", "refuse"),
        ("semicolons", "site;tz\nS01;Australia/Adelaide\n", "refuse"),
        ("too many fields", "site,tz\nS01,Australia/Adelaide,x\n", "refuse"),
        ("lone CR line ends", "site,tz\rS01,Australia/Adelaide\rS02,Australia/Brisbane\r"
         "S03,Australia/Perth\r", "any"),
        ("quoted line break in name", 'site,tz,name\nS01,Australia/Adelaide,"West\ncurve"\n'
         "S02,Australia/Brisbane,x\nS03,Australia/Perth,y\n", "any"),
        ("latin-1 bytes", "site,tz,name\nS01,Australia/Adelaide,Curva \xe9\n".encode("latin-1"),
         "refuse"),
        ("UTF-16", "site,tz\nS01,Australia/Adelaide\n".encode("utf-16"), "refuse"),
        ("NUL bytes", b"site,tz\nS01,Austr\x00alia/Adelaide\n", "refuse"),
):
    case(f"sites.csv: {_name}", "sites", expect=_expect)(_sites(_text))


_GOOD_SITES = "site,tz\nS01,Australia/Adelaide\nS02,Australia/Brisbane\nS03,Australia/Perth\n"
case("sites.csv: BOM", "sites", expect="ok")(_sites(b"\xef\xbb\xbf" + _GOOD_SITES.encode()))
case("sites.csv: CRLF", "sites", expect="ok")(_sites(_GOOD_SITES.replace("\n", "\r\n")))
case("sites.csv: extra columns, quoted comma", "sites", expect="ok")(_sites(
    'site,tz,name,radius_m\nS01,Australia/Adelaide,"Curve, west",300\n'
    "S02,Australia/Brisbane,b,250\nS03,Australia/Perth,c,400\n"))
case("sites.csv: a listed site with no passes", "sites", expect="ok")(
    _sites(_GOOD_SITES + "S99,Australia/Sydney\n"))
case("sites.csv: S03 not listed, no --tz", "sites", expect="any")(
    _sites("site,tz\nS01,Australia/Adelaide\nS02,Australia/Brisbane\n"))
case("sites.csv: is a folder", "sites", expect="refuse")(
    lambda ws: days_args(ws, sites="out"))


@case("sites.csv: S03 not listed, --tz Australia/Perth", "sites", expect="ok")
def _(ws):
    write_text(ws / "N/sites.csv", "site,tz\nS01,Australia/Adelaide\nS02,Australia/Brisbane\n")
    return days_args(ws, "--tz", "Australia/Perth")


# --- the passes folder -----------------------------------------------------------------------

@case("passes: empty folder", "passes", expect="refuse")
def _(ws):
    (ws / "E").mkdir()
    return days_args(ws, passes="E")


@case("passes: only CSV files", "passes", expect="refuse")
def _(ws):
    write_text(ws / "E/site=S01/p.csv", "timestamp,speed_kmh,squeal\n")
    return days_args(ws, passes="E")


@case("passes: hidden and stray files", "passes", expect="ok")
def _(ws):
    write_text(ws / "N/passes/.DS_Store", b"\x00\x00\x00\x01Bud1")
    write_text(ws / "N/passes/site=S01/._part-0.parquet", b"\x00\x05\x16\x07 AppleDouble")
    write_text(ws / "N/passes/site=S02/README.txt", "notes")
    write_text(ws / "N/passes/_SUCCESS", "")
    return days_args(ws)


@case("passes: truncated parquet", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S02")
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    return days_args(ws)


@case("passes: text in a .parquet name", "passes", expect="any",
      note="read by its content (CSV), as every input is")
def _(ws):
    part(ws, "S02").write_text("timestamp,speed_kmh,squeal\n2017-01-01T00:00:00+10,30,0\n")
    return days_args(ws)


@case("passes: zero-row parquet beside the real one", "passes", expect="ok")
def _(ws):
    t = pq.read_table(part(ws, "S02"))
    pq.write_table(t.slice(0, 0), part(ws, "S02").with_name("part-9.parquet"))
    return days_args(ws)


@case("passes: a parquet file with a column twice", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S02")
    t = pq.read_table(p)
    pq.write_table(pa.Table.from_arrays([*t.columns, t["speed_kmh"]],
                                        names=[*t.column_names, "speed_kmh"]), p)
    return days_args(ws)


@case("passes: every file of a site zero-row", "passes", expect="ok")
def _(ws):
    p = part(ws, "S02")
    pq.write_table(pq.read_table(p).slice(0, 0), p)
    return days_args(ws)


@case("passes: site column of numbers below site=S01", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S01")
    set_column(p, "site", [1] * pq.read_metadata(p).num_rows, pa.int64())
    return days_args(ws)


@case("passes: site column disagreeing in some rows, lenient", "passes", expect="ok",
      outputs=("out/days.csv", "out/rej.csv"))
def _(ws):
    p = part(ws, "S01")
    site = ["S01"] * pq.read_metadata(p).num_rows
    site[4] = site[10] = "S02"
    set_column(p, "site", site, pa.string())
    return days_args(ws, "--lenient", "--rejects", ws / "out/rej.csv")


@case("passes: a symlinked site folder (site=S02 elsewhere)", "passes", expect="ok")
def _(ws):
    shutil.move(ws / "N/passes/site=S02", ws / "disk2-S02")
    os.symlink(ws / "disk2-S02", ws / "N/passes/site=S02")
    return days_args(ws)


@case("passes: speed_kmh as text", "passes", expect="any")
def _(ws):
    p = part(ws, "S03")
    set_column(p, "speed_kmh", [str(v) for v in pq.read_table(p)["speed_kmh"].to_pylist()],
               pa.string())
    return days_args(ws)


@case("passes: squeal as text yes/no", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S03")
    set_column(p, "squeal", ["yes" if v else "no" for v in pq.read_table(p)["squeal"].to_pylist()],
               pa.string())
    return days_args(ws)


@case("passes: timestamp as float", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S01")
    ts = pq.read_table(p)["timestamp"].cast(pa.int64()).to_numpy() / 1000.0
    set_column(p, "timestamp", ts, pa.float64())
    return days_args(ws)


@case("passes: missing squeal column", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S01")
    pq.write_table(pq.read_table(p).drop(["squeal"]), p)
    return days_args(ws)


@case("passes: naive timestamps (zone from sites.csv)", "passes", expect="ok")
def _(ws):
    p = part(ws, "S01")
    t = pq.read_table(p)
    local = t["timestamp"].to_pandas().dt.tz_convert("Australia/Adelaide").dt.tz_localize(None)
    set_column(p, "timestamp", pa.array(local.to_numpy(), pa.timestamp("ms")),
               pa.timestamp("ms"))
    return days_args(ws)


@case("passes: column zoned Perth in an Adelaide site", "passes", expect="ok")
def _(ws):
    p = part(ws, "S01")
    set_column(p, "timestamp", pq.read_table(p)["timestamp"].cast(
        pa.timestamp("ms", "Australia/Perth")), pa.timestamp("ms", "Australia/Perth"))
    return days_args(ws)


@case("passes: column zoned Mars/Olympus", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S03")
    t = pq.read_table(p)
    schema = t.schema.set(0, pa.field("timestamp", pa.timestamp("ms", "Mars/Olympus")))
    pq.write_table(pa.Table.from_arrays(t.columns, schema=schema), p)
    write_text(ws / "N/sites.csv", "site,tz\nS01,Australia/Adelaide\nS02,Australia/Brisbane\n")
    return days_args(ws)


@case("passes: unsorted rows", "passes", expect="ok")
def _(ws):
    p = part(ws, "S02")
    t = pq.read_table(p)
    pq.write_table(t.take(pa.array(np.random.default_rng(0).permutation(t.num_rows))), p)
    return days_args(ws)


@case("passes: site=a b folder", "passes", expect="refuse")
def _(ws):
    (ws / "N/passes/site=S01").rename(ws / "N/passes/site=a b")
    return days_args(ws)


@case("passes: empty site= folder name", "passes", expect="refuse")
def _(ws):
    (ws / "N/passes/site=S01").rename(ws / "N/passes/site=")
    return days_args(ws)


@case("passes: nested site=S01/site=S09", "passes", expect="any")
def _(ws):
    y = ws / "N/passes/site=S01/year=2017"
    y.rename(ws / "N/passes/site=S01/site=S09")
    return days_args(ws)


@case("passes: site= folder and a site column that disagree", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S01")
    set_column(p, "site", ["S02"] * pq.read_metadata(p).num_rows, pa.string())
    return days_args(ws)


@case("passes: site= folder and an agreeing site column", "passes", expect="ok")
def _(ws):
    p = part(ws, "S01")
    set_column(p, "site", ["S01"] * pq.read_metadata(p).num_rows, pa.string())
    return days_args(ws)


@case("passes: symlink loop", "passes", expect="any")
def _(ws):
    os.symlink("..", ws / "N/passes/site=S01/loop")
    return days_args(ws)


@case("passes: the same file reachable twice (symlinked folder)", "passes", expect="refuse")
def _(ws):
    os.symlink(ws / "N/passes/site=S01/year=2017", ws / "N/passes/site=S01/again")
    return days_args(ws)


@case("passes: the same file reachable twice (hard link)", "passes", expect="refuse")
def _(ws):
    os.link(part(ws, "S01"), part(ws, "S01").with_name("part-1.parquet"))
    return days_args(ws)


@case("passes: a copy of a file under another name", "passes", expect="refuse")
def _(ws):
    shutil.copy(part(ws, "S01"), part(ws, "S01").with_name("part-1.parquet"))
    return days_args(ws)


@case("passes: rows repeated across two files", "passes", expect="refuse")
def _(ws):
    p = part(ws, "S02")
    t = pq.read_table(p)
    pq.write_table(t.slice(0, t.num_rows // 2 + 100), p)
    pq.write_table(t.slice(t.num_rows // 2), p.with_name("part-1.parquet"))
    return days_args(ws)


@case("passes: a site split by direction (overlapping files)", "passes", expect="ok")
def _(ws):
    p = part(ws, "S03")
    t = pq.read_table(p)
    up = pa.compute.equal(t["direction"], "up")
    pq.write_table(t.filter(up), p)
    pq.write_table(t.filter(pa.compute.invert(up)), p.with_name("part-down.parquet"))
    return days_args(ws)


@case("passes: a file symlinked from outside the folder", "passes", expect="ok")
def _(ws):
    p = part(ws, "S02")
    shutil.move(p, ws / "outside.parquet")
    os.symlink(ws / "outside.parquet", p)
    return days_args(ws)


@case("passes: a folder named x.parquet", "passes", expect="ok")
def _(ws):
    (ws / "N/passes/site=S01/x.parquet").mkdir()
    return days_args(ws)


@case("passes: unreadable file (chmod 000)", "passes", expect="any")
def _(ws):
    os.chmod(part(ws, "S02"), 0)
    return days_args(ws)


@case("passes: --passes a missing folder", "passes", expect="refuse")
def _(ws):
    return days_args(ws, passes="nope")


@case("passes: bad rows in two sites, lenient", "passes", expect="ok",
      outputs=("out/days.csv", "out/rej.csv"))
def _(ws):
    edit_row(part(ws, "S01"), "speed_kmh", 6, -4.0)
    edit_row(part(ws, "S03"), "timestamp", 2, None)
    edit_row(part(ws, "S02"), "speed_kmh", 9, float("nan"))
    return days_args(ws, "--lenient", "--rejects", ws / "out/rej.csv")


@case("passes: bad rows in two sites, strict", "passes", expect="refuse")
def _(ws):
    edit_row(part(ws, "S03"), "speed_kmh", 6, 1e6)
    edit_row(part(ws, "S02"), "squeal", 3, None)
    return days_args(ws)


@case("passes: one file with a site column (several sites)", "passes", expect="ok")
def _(ws):
    parts = []
    for s in ("S01", "S02", "S03"):
        t = pq.read_table(part(ws, s))
        t = t.set_column(0, "timestamp", t["timestamp"].cast(pa.timestamp("ms", "UTC")))
        parts.append(t.append_column("site", pa.array([s] * t.num_rows)))
    pq.write_table(pa.concat_tables(parts), ws / "one.parquet")
    return days_args(ws, passes="one.parquet")


@case("passes: site column with bad ids, lenient", "passes", expect="ok",
      outputs=("out/days.csv", "out/rej.csv"))
def _(ws):
    t = pq.read_table(part(ws, "S01"))
    site = ["S01"] * t.num_rows
    site[3], site[5], site[8] = "a b", None, "../x"
    pq.write_table(t.append_column("site", pa.array(site)), ws / "one.parquet")
    return days_args(ws, "--lenient", "--rejects", ws / "out/rej.csv", passes="one.parquet")


# --- weather ---------------------------------------------------------------------------------

@case("weather: sites absent from the passes", "weather", expect="ok")
def _(ws):
    w = (ws / "N/weather.csv").read_text()
    extra = "".join(f"S77,2017-01-{d:02d},55.0\n" for d in range(1, 10))
    (ws / "N/weather.csv").write_text(w + extra)
    return days_args(ws)


@case("weather: duplicate (site, date), different RH", "weather", expect="refuse")
def _(ws):
    with open(ws / "N/weather.csv", "a") as f:
        f.write("S02,2017-01-05,12.5\n")
    return days_args(ws)


@case("weather: duplicate (site, date), same RH", "weather", expect="ok")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    row = w.iloc[45]
    with open(ws / "N/weather.csv", "a") as f:
        f.write(f"{row['site']},{row['date']},{row['rh_percent']:.1f}\n")
    return days_args(ws)


@case("weather: a row without a site", "weather", expect="refuse")
def _(ws):
    with open(ws / "N/weather.csv", "a") as f:
        f.write(",2017-01-05,40\n")
    return days_args(ws)


@case("weather: a site's weather missing", "weather", expect="ok")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w[w["site"] != "S02"].to_csv(ws / "N/weather.csv", index=False)
    return days_args(ws)


@case("weather: no site column, three sites", "weather", expect="refuse")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w[w["site"] == "S01"][["date", "rh_percent"]].to_csv(ws / "N/weather.csv", index=False)
    return days_args(ws)


@case("weather: two tables with a site column", "weather", expect="ok")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w.iloc[: len(w) // 2].to_csv(ws / "N/w1.csv", index=False)
    w.iloc[len(w) // 2:].to_csv(ws / "N/w2.csv", index=False)
    return days_args(ws, weather=["N/w1.csv", "N/w2.csv"])


@case("weather: two site tables disagreeing about a day", "weather", expect="refuse")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w.to_csv(ws / "N/w1.csv", index=False)
    w.loc[7, "rh_percent"] = 3.0
    w.iloc[5:9].to_csv(ws / "N/w2.csv", index=False)
    return days_args(ws, weather=["N/w1.csv", "N/w2.csv"])


@case("weather: a site table and a plain table", "weather", expect="refuse")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w[w["site"] == "S01"][["date", "rh_percent"]].to_csv(ws / "N/w1.csv", index=False)
    return days_args(ws, weather=["N/weather.csv", "N/w1.csv"])


@case("weather: the same table given twice", "weather", expect="ok")
def _(ws):
    return days_args(ws, weather=["N/weather.csv", "N/weather.csv"])


@case("weather: sub-daily, naive, DST overlap in Adelaide (one date: its day)", "weather",
      expect="ok")
def _(ws):
    rows = ["site,timestamp,rh_percent"]
    for d in pd.date_range("2017-01-01", periods=N_DAYS, freq="D"):
        for s in ("S01", "S02", "S03"):
            rows += [f"{s},{d:%Y-%m-%d} 06:00:00,60", f"{s},{d:%Y-%m-%d} 18:00:00,50"]
    rows.append("S01,2017-04-02 02:30:00,55")  # clocks go back at 03:00 -> 02:00
    (ws / "N/weather.csv").write_text("\n".join(rows) + "\n")
    return days_args(ws)


@case("weather: sub-daily with offsets", "weather", expect="ok")
def _(ws):
    rows = ["site,timestamp,rh_percent"]
    for d in pd.date_range("2017-01-01", periods=N_DAYS, freq="D"):
        for s in ("S01", "S02", "S03"):
            rows += [f"{s},{d:%Y-%m-%d}T06:00:00+10:30,60", f"{s},{d:%Y-%m-%d}T18:00:00+10,50"]
    (ws / "N/weather.csv").write_text("\n".join(rows) + "\n")
    return days_args(ws)


@case("weather: RH 101 in a site table (read as 100)", "weather", expect="ok")
def _(ws):
    with open(ws / "N/weather.csv", "a") as f:
        f.write("S03,2017-03-30,101\n")
    return days_args(ws)


@case("weather: RH 102.5 in a site table", "weather", expect="refuse")
def _(ws):
    with open(ws / "N/weather.csv", "a") as f:
        f.write("S03,2017-03-30,102.5\n")
    return days_args(ws)


@case("weather: empty table", "weather", expect="refuse")
def _(ws):
    (ws / "N/weather.csv").write_text("")
    return days_args(ws)


@case("weather: folder of site folders", "weather", expect="ok")
def _(ws):
    weather_folder(ws)
    return days_args(ws, weather=["W"])


@case("weather: folder, an empty site folder", "weather", expect="ok")
def _(ws):
    weather_folder(ws)
    for f in (ws / "W/site=S03").iterdir():
        f.unlink()
    return days_args(ws, weather=["W"])


@case("weather: folder, bad site id", "weather", expect="refuse")
def _(ws):
    weather_folder(ws)
    (ws / "W/site=S03").rename(ws / "W/site=S 03")
    return days_args(ws, weather=["W"])


@case("weather: folder, hidden files and a stray file", "weather", expect="ok")
def _(ws):
    weather_folder(ws)
    write_text(ws / "W/site=S01/.DS_Store", b"\x00\x00\x00\x01Bud1")
    write_text(ws / "W/README.txt", "notes")
    return days_args(ws, weather=["W"])


@case("weather: folder, BoM and generic file agreeing", "weather", expect="ok")
def _(ws):
    weather_folder(ws)
    w = pd.read_csv(ws / "W/site=S01/weather.csv")
    first = w.iloc[:10]
    write_text(ws / "W/site=S01/IDCJDW5001.201701.csv", bom_daily(
        [f"{pd.Timestamp(d):%Y-%m-%d}" for d in first["date"]],
        [int(v) for v in first["rh_percent"].round()], [int(v) for v in
                                                         first["rh_percent"].round()]))
    w.iloc[10:].to_csv(ws / "W/site=S01/weather.csv", index=False)
    return days_args(ws, weather=["W"])


@case("weather: folder, BoM and generic file disagreeing", "weather", expect="refuse")
def _(ws):
    weather_folder(ws)
    write_text(ws / "W/site=S01/IDCJDW5001.201701.csv", bom_daily(
        ["2017-01-03", "2017-01-04"], [10, 10], [20, 20]))
    return days_args(ws, weather=["W"])


@case("weather: folder with no site folders", "weather", expect="refuse")
def _(ws):
    (ws / "W").mkdir()
    (ws / "W/weather.csv").write_text((ws / "N/weather.csv").read_text())
    return days_args(ws, weather=["W"])


@case("weather: parquet table with a site column", "weather", expect="ok")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w.to_parquet(ws / "N/weather.parquet")
    return days_args(ws, weather=["N/weather.parquet"])


# --- engine options ---------------------------------------------------------------------------

def _dask(*extra, expect="refuse"):
    return dict(expect=expect, engines=("dask",), engine_args=False, compare=False,
                setup=lambda ws: days_args(ws, "--engine", "dask", *extra))


for _addr in ("tcp://127.0.0.1:1", "tcp://", "http://x", "tcp://127.0.0.1:99999",
              "tcp://no-such-host.invalid:8786", "garbage", "inproc://x", "tls://127.0.0.1:1",
              "tcp://[::1", "ucx://127.0.0.1:1"):
    _kw = _dask("--scheduler", _addr)
    CASES.append(Case(f"--scheduler {_addr}", "engine options", **_kw))
def _listener_case(accept: bool):
    """A scheduler address where something listens that is not a Dask scheduler: a socket
    that accepts and says nothing (``accept``), or a Dask scheduler without workers."""
    def setup(ws):
        if accept:
            srv = socket.socket()
            srv.bind(("127.0.0.1", 0))
            srv.listen(5)
            _KEEP.append(srv)
            address = f"tcp://127.0.0.1:{srv.getsockname()[1]}"
        else:
            with socket.socket() as s:
                s.bind(("127.0.0.1", 0))
                port = s.getsockname()[1]
            _KEEP.append(subprocess.Popen(
                [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                 "--dashboard-address", ":0"], stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL))
            time.sleep(4)
            address = f"tcp://127.0.0.1:{port}"
        return days_args(ws, "--engine", "dask", "--scheduler", address)
    return setup


_KEEP: list = []  # sockets and schedulers of the two cases above, closed at the end
CASES.append(Case("--scheduler: a socket that is no scheduler", "engine options",
                  _listener_case(True), expect="refuse", engines=("dask",), engine_args=False))
CASES.append(Case("--scheduler: a scheduler without workers", "engine options",
                  _listener_case(False), expect="refuse", engines=("dask",),
                  engine_args=False))
for _w in ("0", "-1", "1e9", "1.5", "abc", "1000000000"):
    _kw = _dask("--workers", _w)
    CASES.append(Case(f"--workers {_w}", "engine options", **_kw))
CASES.append(Case("--workers 1", "engine options", **_dask("--workers", "1", expect="ok")))
CASES.append(Case("--scheduler with --engine duckdb", "engine options", expect="refuse",
                  engines=("duckdb",), engine_args=False, compare=False,
                  setup=lambda ws: days_args(ws, "--engine", "duckdb", "--scheduler",
                                             "tcp://127.0.0.1:1")))
CASES.append(Case("--engine spark", "engine options", expect="refuse", engines=("x",),
                  engine_args=False, compare=False,
                  setup=lambda ws: days_args(ws, "--engine", "spark")))


@case("single file, site=S01 folder, every engine", "engine options", expect="ok")
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w[w["site"] == "S01"].to_csv(ws / "N/w1.csv", index=False)
    return days_args(ws, passes=str(part(ws).relative_to(ws)), weather=["N/w1.csv"])


@case("single CSV passes file, every engine", "engine options", expect="ok")
def _(ws):
    t = pq.read_table(part(ws)).to_pandas()
    t["timestamp"] = t["timestamp"].dt.strftime("%Y-%m-%dT%H:%M:%S.%f%z")
    t.to_csv(ws / "p.csv", index=False)
    w = pd.read_csv(ws / "N/weather.csv")
    w[w["site"] == "S01"][["date", "rh_percent"]].to_csv(ws / "N/w1.csv", index=False)
    return days_args(ws, "--tz", "Australia/Adelaide", passes="p.csv", weather=["N/w1.csv"],
                     sites=None)


# --- the manifest of a synthetic network kept -------------------------------------------------

@case("synthetic network: a passes file cut short", "manifest", expect="refuse")
def _(ws):
    shutil.copy(ws / "truth.json.saved", ws / "N/truth.json")
    p = part(ws, "S02")
    pq.write_table(pq.read_table(p).slice(0, 50), p)
    return days_args(ws)


@case("synthetic network: --out = truth.json", "manifest", expect="refuse")
def _(ws):
    shutil.copy(ws / "truth.json.saved", ws / "N/truth.json")
    return days_args(ws, out="N/truth.json")


# --- fit --by site ----------------------------------------------------------------------------

@case("fit: a site with two days of weather", "fit", expect="any", outputs=())
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    keep = (w["site"] != "S03") | w["date"].isin(["2017-01-02", "2017-01-03"])
    w[keep].to_csv(ws / "N/weather.csv", index=False)
    return fit_args(ws)


@case("fit: a site with no weather", "fit", expect="ok", outputs=())
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w[w["site"] != "S03"].to_csv(ws / "N/weather.csv", index=False)
    return fit_args(ws)


@case("fit: constant RH at one site", "fit", expect="any", outputs=())
def _(ws):
    w = pd.read_csv(ws / "N/weather.csv")
    w.loc[w["site"] == "S02", "rh_percent"] = 50.0
    w.to_csv(ws / "N/weather.csv", index=False)
    return fit_args(ws)


@case("fit: --plot with --by site", "fit", expect="ok", outputs=("out/x.png",))
def _(ws):
    return fit_args(ws, "--plot", ws / "out/x.png")


@case("fit: no squeal at one site", "fit", expect="ok", outputs=(),
      note="that site's reason in the report, the others and the pooled fit as usual")
def _(ws):
    p = part(ws, "S02")
    set_column(p, "squeal", [False] * pq.read_metadata(p).num_rows)
    return fit_args(ws)


@case("fit: one squeal at every site", "fit", expect="refuse", outputs=(),
      note="no site can be fitted: one line with the sites' reasons")
def _(ws):
    for s in ("S01", "S02", "S03"):
        p = part(ws, s)
        n = pq.read_metadata(p).num_rows
        set_column(p, "squeal", [k == n // 2 for k in range(n)])
    return fit_args(ws)


# --- options: one validation pass before anything is read -------------------------------------

case("--passes given twice (the same folder)", "options", expect="refuse")(
    lambda ws: days_args(ws, "--passes", ws / "N/passes"))
case("--weather given twice (accumulates)", "options", expect="ok")(
    lambda ws: days_args(ws, "--weather", ws / "N/weather.csv"))
case("--tz given twice", "options", expect="refuse")(
    lambda ws: days_args(ws, "--tz", "Australia/Perth", "--tz", "UTC"))
case("--tz localtime", "options", expect="refuse")(
    lambda ws: days_args(ws, "--tz", "localtime"))
case("--sites without --by site", "options", expect="refuse")(
    lambda ws: [a for a in days_args(ws) if a not in ("--by", "site")])
case("fit --holdout-from with --by site", "options", expect="refuse", outputs=())(
    lambda ws: fit_args(ws, "--holdout-from", "2017-01-20"))
case("fit --interval days with --by site (pooled too)", "options", expect="ok", outputs=())(
    lambda ws: fit_args(ws, "--interval", "days"))
case("fit --plot a.pgf with --by site", "options", expect="refuse", outputs=())(
    lambda ws: fit_args(ws, "--plot", ws / "out/a.pgf"))
case("fit --mu1 -2.2e-3 (scientific notation)", "options", expect="ok", outputs=())(
    lambda ws: fit_args(ws, "--mu1", "-2.2e-3"))
case("--rh-at rail with --by site", "options", expect="refuse")(
    lambda ws: days_args(ws, "--rh-at", "rail", "--rail-offset-c", "5"))
case("compare with --by site", "options", expect="refuse", outputs=(), engine_args=False,
     engines=("x",))(
    lambda ws: days_args(ws, out=None, command="compare"))


# --- output formats by name -------------------------------------------------------------------

for _name, _expect in (("days.csv.gz", "ok"), ("DAYS.PARQUET", "ok"), ("days.CSV", "ok"),
                       ("days.txt", "refuse"), ("days", "refuse")):
    case(f"--out {_name}", "output formats", expect=_expect, outputs=(f"out/{_name}",))(
        lambda ws, n=_name: days_args(ws, out=f"out/{n}"))
case("--rejects rej.parquet", "output formats", expect="ok",
     outputs=("out/days.csv", "out/rej.parquet"))(
    lambda ws: days_args(ws, "--lenient", "--rejects", ws / "out/rej.parquet"))


@case("failed run: an earlier --rejects file kept", "output formats", expect="refuse",
      outputs=())
def _(ws):
    write_text(ws / "out/rej.csv", EARLIER)
    p = part(ws, "S02")  # a file cut short: refused, --lenient or not
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    return days_args(ws, "--lenient", "--rejects", ws / "out/rej.csv")


# --- simulate --sites ---------------------------------------------------------------------------

def _sim(*extra, expect="refuse", outputs=()):
    return dict(expect=expect, engines=("-",), engine_args=False, compare=False,
                outputs=outputs,
                setup=lambda ws: ["simulate", "--years", "0.02", *[
                    str(ws / a[3:]) if a.startswith("WS/") else a for a in extra]])


for _n, _extra, _exp, _outs in (
        ("--sites 0", ("--sites", "0", "--out", "WS/S"), "refuse", ()),
        ("--sites -2", ("--sites", "-2", "--out", "WS/S"), "refuse", ()),
        ("--sites abc", ("--sites", "abc", "--out", "WS/S"), "refuse", ()),
        ("--sites 100000", ("--sites", "100000", "--out", "WS/S"), "refuse", ()),
        ("--sites 2 --format csv", ("--sites", "2", "--format", "csv", "--out", "WS/S"),
         "refuse", ()),
        ("--sites 2 --out an existing file", ("--sites", "2", "--out", "WS/out/days.csv"),
         "refuse", ()),
        ("--sites 2 --out the user's network", ("--sites", "2", "--out", "WS/N"),
         "refuse", ()),
        ("--sites 2 --force over the user's network", ("--sites", "2", "--force", "--out",
                                                       "WS/N"), "refuse", ()),
        ("--sites 2 --out inside the passes folder", ("--sites", "2", "--out",
                                                       "WS/N/passes/sim"), "refuse", ()),
        ("--sites 2 --out new folder", ("--sites", "2", "--out", "WS/S"), "ok", ("S",)),
):
    CASES.append(Case(f"simulate {_n}", "simulate", **_sim(*_extra, expect=_exp,
                                                           outputs=_outs)))


# --------------------------------------------------------------------------------------------
# Running a case
# --------------------------------------------------------------------------------------------

def snapshot(ws: Path) -> dict[str, str]:
    """Relative path -> SHA-256 (or link target) of everything below ``ws``, links not
    followed."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(ws):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(ws))
            if p.is_symlink():
                out[rel] = "link:" + os.readlink(p)
            elif p.is_dir():
                out[rel] = "dir"
            else:
                try:
                    out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
                except PermissionError:
                    out[rel] = f"unreadable:{p.stat().st_mtime_ns}"
    return out


@dataclass
class Run:
    engine: str
    status: int | None
    stderr: list[str]
    stdout: str
    seconds: float
    changed: list[str]
    outputs: dict = field(default_factory=dict)  # rel path -> content (frame or bytes)


def run_case(c: Case, engine: str, base: Path, scratch: Path, scheduler: str | None) -> Run:
    ws = Path(tempfile.mkdtemp(dir=scratch, prefix="ws-"))
    shutil.copytree(base, ws, dirs_exist_ok=True, symlinks=True)
    args = c.setup(ws)
    if c.engine_args:
        args += ["--engine", engine]
        if engine == "dask" and scheduler:
            args += ["--scheduler", scheduler]
    before = snapshot(ws)
    start = time.monotonic()
    try:
        proc = subprocess.run([str(SQUEAL), *args], capture_output=True, text=True,
                              timeout=TIMEOUT_S, cwd=ws)
        status, out, err = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired as e:
        status, out, err = None, e.stdout or "", (e.stderr or b"").decode() + "\nTIMEOUT"
        if isinstance(out, bytes):
            out = out.decode()
    seconds = time.monotonic() - start
    after = snapshot(ws)
    allowed = set(c.outputs) if status == 0 else set()
    changed = sorted(k for k in set(before) | set(after)
                     if before.get(k) != after.get(k)
                     and not any(k == a or k.startswith(a + "/") for a in allowed)
                     and not (status == 0 and after.get(k) == "dir" and k not in before
                              and any(a.startswith(k + "/") for a in allowed)))
    outputs = {}
    if status == 0:
        for rel in c.outputs:
            p = ws / rel
            if p.is_file():
                outputs[rel] = (pd.read_parquet(p) if rel.endswith(".parquet")
                                else p.read_bytes().replace(str(ws).encode(), b"WS"))
    norm = [line.replace(str(ws), "WS") for line in err.splitlines()]
    # the engine's own name appears in success reports; compare the rest
    stdout = out.replace(str(ws), "WS")
    for e in ENGINES:
        stdout = stdout.replace(f'"engine": "{e}"', '"engine": "E"')
    os.chmod(ws, 0o755)
    for dirpath, _, filenames in os.walk(ws):
        for name in filenames:
            p = Path(dirpath) / name
            if not p.is_symlink():
                os.chmod(p, 0o644)
    shutil.rmtree(ws, ignore_errors=True)
    return Run(engine, status, norm, stdout, seconds, changed, outputs)


def same_outputs(a: Run, b: Run) -> str | None:
    if set(a.outputs) != set(b.outputs):
        return "different outputs written"
    for rel in a.outputs:
        x, y = a.outputs[rel], b.outputs[rel]
        if isinstance(x, bytes):
            if x != y:
                return f"{rel} differs"
            continue
        if list(x.columns) != list(y.columns) or len(x) != len(y):
            return f"{rel} differs in shape"
        for col in x.columns:
            if x[col].dtype.kind == "f":
                if not np.allclose(x[col], y[col], rtol=1e-9, atol=0):
                    return f"{rel} column {col} differs"
            elif not (x[col].astype(str) == y[col].astype(str)).all():
                return f"{rel} column {col} differs"
    return None


def same_json(a: str, b: str, rtol: float = 1e-9) -> bool:
    """Two JSON reports equal but for rounding (numbers to ``rtol`` relative; the fits carry
    the day means' last-bit differences between engines through their arithmetic)."""
    import json

    def close(x, y) -> bool:
        if isinstance(x, dict):
            return isinstance(y, dict) and x.keys() == y.keys() and all(
                close(x[k], y[k]) for k in x)
        if isinstance(x, list):
            return isinstance(y, list) and len(x) == len(y) and all(map(close, x, y))
        if isinstance(x, float) and isinstance(y, (int, float)):
            return abs(x - y) <= rtol * max(abs(x), abs(y), 1e-300)
        return x == y

    try:
        return close(json.loads(a), json.loads(b))
    except ValueError:
        return False


def judge(c: Case, runs: list[Run]) -> list[str]:
    problems = []
    for r in runs:
        tag = f"[{r.engine}]"
        if r.status is None:
            problems.append(f"{tag} timed out after {TIMEOUT_S} s")
            continue
        if any("Traceback" in line for line in r.stderr):
            problems.append(f"{tag} traceback: {r.stderr[-1][:150]}")
        if r.status not in (0, 2, 130, 143):
            problems.append(f"{tag} exit {r.status}: {(r.stderr or [''])[-1][:150]}")
        if r.status == 2 and len(r.stderr) != 1:
            problems.append(f"{tag} {len(r.stderr)} stderr lines on exit 2: "
                            f"{' | '.join(r.stderr)[:200]}")
        if r.changed:
            problems.append(f"{tag} files changed/left: {', '.join(r.changed[:4])}")
        if c.expect == "ok" and r.status != 0:
            problems.append(f"{tag} expected success, got {r.status}: "
                            f"{(r.stderr or [''])[-1][:150]}")
        if c.expect == "refuse" and r.status != 2:
            problems.append(f"{tag} expected a refusal, got exit {r.status}")
        if r.status == 2 and r.seconds > 30:
            problems.append(f"{tag} took {r.seconds:.0f} s to refuse")
    if c.compare and len(runs) > 1:
        ref = runs[0]
        for r in runs[1:]:
            if r.status != ref.status:
                problems.append(f"engines disagree: {ref.engine} {ref.status}, {r.engine} "
                                f"{r.status}")
            elif r.status == 2 and r.stderr != ref.stderr:
                problems.append(f"messages differ: {ref.engine}: {ref.stderr[:1]} / "
                                f"{r.engine}: {r.stderr[:1]}")
            elif r.status == 0:
                diff = same_outputs(ref, r)
                if diff:
                    problems.append(f"{ref.engine} vs {r.engine}: {diff}")
                elif r.stdout != ref.stdout and not same_json(r.stdout, ref.stdout):
                    problems.append(f"{ref.engine} vs {r.engine}: stdout differs")
    return problems


# --------------------------------------------------------------------------------------------
# Signals and orphan workers
# --------------------------------------------------------------------------------------------

def our_dask_processes(exclude: set[int]) -> list[psutil.Process]:
    found = []
    for p in psutil.process_iter(["pid", "cmdline"]):
        cmd = " ".join(p.info["cmdline"] or [])
        if p.info["pid"] in exclude or str(BIN) not in cmd:
            continue
        if "distributed" in cmd or "dask" in cmd or "multiprocessing" in cmd:
            found.append(p)
    return found


def signal_cases(base: Path, scratch: Path, exclude: set[int]) -> list[dict]:
    rows = []
    base = make_base(scratch, 730, "signals")  # 2 years: the query runs long enough to hit
    plan = {"duckdb": [(signal.SIGINT, 0.4), (signal.SIGTERM, 0.7), (signal.SIGINT, 1.0),
                       (signal.SIGTERM, 1.3), (signal.SIGINT, 1.7), (signal.SIGTERM, 2.1),
                       (signal.SIGINT, 2.5), (signal.SIGTERM, 3.0), (signal.SIGHUP, 1.5),
                       (signal.SIGHUP, 2.8)],
            "dask": [(signal.SIGINT, 1.0), (signal.SIGTERM, 2.0), (signal.SIGINT, 3.0),
                     (signal.SIGTERM, 4.0), (signal.SIGTERM, 6.0), (signal.SIGHUP, 3.5)]}
    for engine, extra in (("duckdb", []), ("dask", ["--workers", "2"])):
        for sig, delay in plan[engine]:
            ws = Path(tempfile.mkdtemp(dir=scratch, prefix="sig-"))
            shutil.copytree(base, ws, dirs_exist_ok=True)
            args = days_args(ws, "--engine", engine, *extra, out="out/days.csv")
            before = snapshot(ws)
            proc = subprocess.Popen([str(SQUEAL), *args], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True, cwd=ws)
            time.sleep(delay)
            children = []
            try:
                children = psutil.Process(proc.pid).children(recursive=True)
            except psutil.NoSuchProcess:
                pass
            proc.send_signal(sig)
            try:
                out, err = proc.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, err = proc.communicate()
                err += "\nTIMEOUT"
            time.sleep(1.0)
            alive = [c.pid for c in children if c.is_running()
                     and c.status() != psutil.STATUS_ZOMBIE]
            for c in children:
                if c.is_running():
                    c.kill()
            after = snapshot(ws)
            changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k)
                             and not (proc.returncode == 0 and k == "out/days.csv"))
            lines = err.strip().splitlines()
            problems = []
            if proc.returncode not in (0, 128 + sig):
                problems.append(f"exit {proc.returncode}")
            if proc.returncode == 128 + sig and lines != ["squeal: interrupted"]:
                problems.append(f"stderr: {' | '.join(lines)[:200]}")
            if any("Traceback" in line for line in lines):
                problems.append("traceback")
            if changed:
                problems.append(f"files changed/left: {', '.join(changed)}")
            if alive:
                problems.append(f"{len(alive)} child processes left running")
            rows.append({"case": f"{signal.Signals(sig).name} after {delay} s, {engine}",
                         "kind": "signals", "status": proc.returncode, "problems": problems,
                         "children": len(children)})
            shutil.rmtree(ws, ignore_errors=True)
    ours = [p.pid for p in _KEEP if isinstance(p, subprocess.Popen)]
    for pid in [*exclude, *ours]:  # the shared cluster's and the cases' own, as they are now
        try:
            exclude |= {pid} | {c.pid for c in psutil.Process(pid).children(recursive=True)}
        except psutil.NoSuchProcess:
            pass
    left = our_dask_processes(exclude)
    rows.append({"case": "no orphan dask processes after everything", "kind": "signals",
                 "status": None, "problems": [f"{len(left)} left: {[p.pid for p in left]}"]
                 if left else [], "children": 0})
    return rows


# --------------------------------------------------------------------------------------------

def start_cluster() -> tuple[str, list[subprocess.Popen]]:
    from distributed import Client

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                               str(port), "--dashboard-address", ":0"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nworkers", "2",
                                   "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    deadline = time.monotonic() + 90
    while True:
        try:
            with Client(address, timeout="5s") as client:
                if len(client.scheduler_info()["workers"]) >= 2:
                    return address, procs
        except OSError:
            pass
        if time.monotonic() > deadline:
            raise RuntimeError("the dask cluster did not start")
        time.sleep(0.5)


def stop_cluster(procs) -> None:
    for p in reversed(procs):
        p.terminate()
    for p in reversed(procs):
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", help="run the cases whose name matches this regular expression")
    parser.add_argument("--csv", type=Path, help="write one row per case here")
    parser.add_argument("--no-signals", action="store_true")
    parser.add_argument("--signals-only", action="store_true")
    args = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="hostile-network-"))
    rows = []
    procs: list[subprocess.Popen] = []
    try:
        base = make_base(scratch)
        cases = [c for c in CASES if (not args.only or re.search(args.only, c.name))
                 and not args.signals_only]
        scheduler = None
        if any("dask" in c.engines and c.engine_args for c in cases):
            scheduler, procs = start_cluster()
        for c in cases:
            runs = [run_case(c, e, base, scratch, scheduler) for e in c.engines]
            problems = judge(c, runs)
            rows.append({"case": c.name, "kind": c.kind,
                         "status": "/".join(str(r.status) for r in runs),
                         "stderr_lines": "/".join(str(len(r.stderr)) for r in runs),
                         "traceback": any(any("Traceback" in x for x in r.stderr) for r in runs),
                         "changed": sum(len(r.changed) for r in runs),
                         "seconds": "/".join(f"{r.seconds:.1f}" for r in runs),
                         "problems": problems,
                         "message": (runs[0].stderr or [""])[0][:160]})
            mark = "FAIL" if problems else "ok  "
            print(f"{mark} {c.kind:15s} {c.name:55s} {rows[-1]['status']:10s} "
                  f"{rows[-1]['seconds']}", flush=True)
            for p in problems:
                print(f"       {p}", flush=True)
            if not problems and runs[0].stderr and runs[0].status == 2:
                print(f"       {runs[0].stderr[0][:160]}", flush=True)
        exclude = {p.pid for p in procs} | {c.pid for p in procs for c in
                                             psutil.Process(p.pid).children(recursive=True)}
        if not args.no_signals and (args.signals_only or not args.only):
            for r in signal_cases(base, scratch, exclude):
                rows.append({**r, "stderr_lines": "", "traceback": "", "changed": "",
                             "seconds": "", "message": ""})
                mark = "FAIL" if r["problems"] else "ok  "
                print(f"{mark} {r['kind']:15s} {r['case']:55s} {r['status']}", flush=True)
                for p in r["problems"]:
                    print(f"       {p}", flush=True)
    finally:
        stop_cluster(procs + [k for k in _KEEP if isinstance(k, subprocess.Popen)])
        for k in _KEEP:
            if isinstance(k, socket.socket):
                k.close()
        shutil.rmtree(scratch, ignore_errors=True)
    n_fail = sum(bool(r["problems"]) for r in rows)
    kinds: dict[str, int] = {}
    for r in rows:
        kinds[r["kind"]] = kinds.get(r["kind"], 0) + 1
    print(f"\n{len(rows)} cases ({', '.join(f'{k} {v}' for k, v in kinds.items())}); "
          f"{n_fail} failed")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]), extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({**r, "problems": " ; ".join(r["problems"])})
    return 1 if n_fail else 0


if __name__ == "__main__":
    sys.exit(main())
