"""Write a small FABRICATED vendor export, as a wayside system and a weather station hand it out.

Nothing here is field data: every pass and reading is drawn from a seeded random generator, in
the layouts real exports come in, so that ``squeal`` can be tried on files it was not written
for. The script uses numpy and the standard library only (not ``squeal``), so the files it
writes are an independent test of the readers.

Two sites (``--site``):

- ``sydney`` (default): monthly CSV files ``passes/YYYY-MM.csv`` with ``Date`` (dd/mm/yyyy),
  ``Time`` (hh:mm:ss, local time with daylight saving), ``Train``, ``Axle Speed (km/h)`` and
  ``Squeal`` (Yes/No); an hourly station file ``weather_hourly.csv`` (``Date/Time``,
  ``RH (%)``) logged in standard time (UTC+10) all year; ``passes_format.toml`` and
  ``weather_format.toml`` that describe them. Trains run in the hour the clocks go back (7
  April 2019, 02:00-03:00 happens twice), axles of a train share a second and a speed, one day's
  weather is cut to three afternoon readings, and fog reads 101 % now and then.
- ``perth``: one file ``passes.csv`` with ``Timestamp (AWST)``, ``Speed (km/h)`` and only
  ``Max Level (dB)`` (squeal = level >= 90 dB); Bureau of Meteorology "Daily Weather
  Observations" files ``bom/IDCJDW6110.YYYYMM.csv`` (cp1252, 9 am and 3 pm humidity); and
  ``passes_format.toml``.

Usage::

    python data/examples/make_vendor_example.py OUT [--site sydney|perth] [--seed 0]
    squeal days --passes 'OUT/passes/*.csv' --passes-format OUT/passes_format.toml \\
        --weather OUT/weather_hourly.csv --weather-format OUT/weather_format.toml \\
        --tz Australia/Sydney
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
from pathlib import Path
from zoneinfo import ZoneInfo

import numpy as np

START = dt.date(2019, 3, 1)
N_DAYS = 61  # March and April 2019: the clocks go back on 7 April in Sydney
AXLE_SPACING_S = 0.45


def _rh_of_hour(day: int, hour: float, rng) -> float:
    """A humidity with a daily cycle: highest near dawn, lowest mid-afternoon [%]."""
    base = 62 + 12 * math.sin(day / 9.0)
    return base + 18 * math.cos(2 * math.pi * (hour - 5) / 24) + rng.normal(0, 3)


def _trains(rng, day: dt.date, tz: ZoneInfo):
    """(first axle instant, axles, speed km/h) of each train of a local day; instants UTC."""
    start = dt.datetime.combine(day, dt.time(0), tz)
    out = []
    for _ in range(rng.poisson(9)):
        local = start + dt.timedelta(seconds=float(rng.uniform(120, 86_000)))
        out.append((local.astimezone(dt.UTC), int(rng.integers(40, 120)),
                    float(rng.normal(38, 9))))
    if day == dt.date(2019, 4, 7) and tz.key == "Australia/Sydney":
        # 02:36 happens twice: once in daylight time (15:36 UTC on the 6th), once in standard
        # time (16:36 UTC); both are 7 April in Sydney
        for utc in (dt.datetime(2019, 4, 6, 15, 36, 5, tzinfo=dt.UTC),
                    dt.datetime(2019, 4, 6, 16, 36, 7, tzinfo=dt.UTC)):
            out.append((utc, 96, 35.0))
    return sorted(out)


def _axles(rng, trains, tz: ZoneInfo, rh_of):
    """One row per axle: (local wall time, train number, speed km/h, squeal)."""
    rows = []
    for number, (utc, n_axles, speed) in enumerate(trains, start=1):
        for k in range(n_axles):
            when = (utc + dt.timedelta(seconds=k * AXLE_SPACING_S)).astimezone(tz)
            v = max(5.0, round(speed + rng.normal(0, 0.05), 1))  # one speed per train
            rh = rh_of(when)
            p = 1 / (1 + math.exp(-(rh - 75) / 6)) * (0.06 if v > 45 else 0.12)
            rows.append((when, number, v, bool(rng.random() < p)))
    return rows


def sydney(out: Path, seed: int) -> None:
    tz = ZoneInfo("Australia/Sydney")
    rng = np.random.default_rng(seed)
    standard = dt.timezone(dt.timedelta(hours=10))
    readings = {}  # standard-time hour -> RH
    for d in range(N_DAYS + 1):
        for h in range(24):
            when = dt.datetime.combine(START + dt.timedelta(days=d), dt.time(h), standard)
            readings[when] = min(101.0, max(5.0, round(_rh_of_hour(d, h, rng), 1)))
    fog = list(readings)[100::400]
    for when in fog:
        readings[when] = 101.0
    cut = dt.date(2019, 3, 20)  # this day's logger kept only three afternoon readings
    for when in list(readings):
        local = when.astimezone(tz)
        if local.date() == cut and local.hour not in (13, 14, 15):
            del readings[when]

    def rh_of(when):
        key = when.astimezone(standard).replace(minute=0, second=0, microsecond=0)
        return readings.get(key, 60.0)

    rows = []
    for d in range(N_DAYS):
        day = START + dt.timedelta(days=d)
        rows += _axles(rng, _trains(rng, day, tz), tz, rh_of)
    rows.sort(key=lambda r: r[0].astimezone(dt.UTC))
    (out / "passes").mkdir(parents=True, exist_ok=True)
    for month in sorted({(r[0].year, r[0].month) for r in rows}):
        lines = ["Date,Time,Train,Axle Speed (km/h),Squeal"]
        lines += [f"{w:%d/%m/%Y},{w:%H:%M:%S},{n},{v:.1f},{'Yes' if s else 'No'}"
                  for w, n, v, s in rows if (w.year, w.month) == month]
        (out / "passes" / f"{month[0]:04d}-{month[1]:02d}.csv").write_text(
            "\r\n".join(lines) + "\r\n", encoding="utf-8")
    lines = ['"Date/Time","RH (%)"']
    lines += [f"{w:%Y-%m-%d %H:%M},{v:.1f}" for w, v in sorted(readings.items())]
    (out / "weather_hourly.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (out / "passes_format.toml").write_text(
        '# The wayside system\'s monthly export (local time, daylight saving included)\n'
        'timestamp = ["Date", "Time"]\n'
        'timestamp_format = "%d/%m/%Y %H:%M:%S"\n'
        'tz = "Australia/Sydney"\n'
        'speed_kmh = "Axle Speed (km/h)"\n'
        'squeal = "Squeal"\n'
        'squeal_true = ["Yes"]\n'
        'squeal_false = ["No"]\n'
        'train_id = "Train"\n', encoding="utf-8")
    (out / "weather_format.toml").write_text(
        '# The station logs Australian Eastern Standard Time all year\n'
        'timestamp = "Date/Time"\n'
        'timestamp_format = "%Y-%m-%d %H:%M"\n'
        'tz = "+10:00"\n'
        'rh_percent = "RH (%)"\n', encoding="utf-8")


_DWO_HEADER = (',"Date","Minimum temperature (\u00b0C)","Maximum temperature (\u00b0C)",'
               '"9am relative humidity (%)","3pm relative humidity (%)"')


def perth(out: Path, seed: int) -> None:
    tz = ZoneInfo("Australia/Perth")
    rng = np.random.default_rng(seed)
    days = [START + dt.timedelta(days=d) for d in range(N_DAYS)]
    dwo = {d: (round(_rh_of_hour(k, 9, rng)), round(_rh_of_hour(k, 15, rng)))
           for k, d in enumerate(days)}
    dwo[dt.date(2019, 3, 12)] = (dwo[dt.date(2019, 3, 12)][0], None)  # no 3 pm reading

    def rh_of(when):
        nine, three = dwo[when.date()]
        return nine if three is None else (nine + three) / 2

    rows = []
    for day in days:
        rows += _axles(rng, _trains(rng, day, tz), tz, rh_of)
    rows.sort(key=lambda r: r[0])
    lines = ["Timestamp (AWST),Speed (km/h),Max Level (dB)"]
    for w, _, v, s in rows:
        level = rng.uniform(90.0, 104.0) if s else rng.uniform(62.0, 89.9)
        if rng.random() < 0.002:
            level = 90.0  # exactly at the threshold: a squeal
        lines.append(f"{w:%Y-%m-%d %H:%M:%S},{v:.1f},{level:.1f}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "passes.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (out / "bom").mkdir(exist_ok=True)
    for month in sorted({(d.year, d.month) for d in days}):
        text = [f'"Daily Weather Observations for Fabricated Curve, Western Australia for '
                f'{dt.date(*month, 1):%B %Y}"', '"Invented values in the Bureau\'s layout"', "",
                _DWO_HEADER]
        for d in days:
            if (d.year, d.month) == month:
                nine, three = dwo[d]
                text.append(f",{d.year}-{d.month}-{d.day},12.0,25.0,{nine},"
                            f"{'' if three is None else three}")
        (out / "bom" / f"IDCJDW6110.{month[0]}{month[1]:02d}.csv").write_bytes(
            ("\r\n".join(text) + "\r\n").encode("cp1252"))
    (out / "passes_format.toml").write_text(
        '# One file; the system records the maximum level of each axle, not a squeal flag\n'
        'timestamp = "Timestamp (AWST)"\n'
        'timestamp_format = "%Y-%m-%d %H:%M:%S"\n'
        'tz = "Australia/Perth"\n'
        'speed_kmh = "Speed (km/h)"\n'
        'squeal_level_db = "Max Level (dB)"\n'
        'squeal_threshold_db = 90\n', encoding="utf-8")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="folder to write (created)")
    parser.add_argument("--site", choices=("sydney", "perth"), default="sydney")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    (sydney if args.site == "sydney" else perth)(args.out, args.seed)


if __name__ == "__main__":
    main()
