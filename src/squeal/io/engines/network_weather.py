"""The weather of a network: a table with a ``site`` column, a folder of ``site=<id>/`` folders
of one-site weather files (BoM files included), or one site's own weather file(s)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from squeal.errors import InputError, SquealError
from squeal.io import humidity, tables, timestamps
from squeal.io import network as nw
from squeal.io import weather as wx
from squeal.io.engines.reader import scatter_by_site, site_checks
from squeal.io.inputs import DEFAULT_MIN_READINGS


@dataclass
class NetworkWeather:
    """Daily mean RH per site, and the account of the weather rows."""

    by_site: dict[str, humidity.DailyHumidity]
    source_format: str
    n_rows_read: int
    n_rows_unused: int
    rejects: pd.DataFrame


def read_site_weather(path, zone_of, lenient: bool = False,
                      min_readings: int = DEFAULT_MIN_READINGS) -> NetworkWeather:
    """Daily mean RH per site from one table with a ``site`` column: ``site,date,rh_percent``
    (daily) or ``site,timestamp,rh_percent`` (sub-daily, averaged per local day of the site's
    zone by the one rule of every sub-daily reader, :mod:`squeal.io.humidity`). Rows are
    checked as the one-site reader checks them (the one humidity tolerance too), plus the
    site id."""
    path = Path(path)
    head = tables.sniff(path, "weather")
    if tables.is_parquet(head):
        try:
            names = list(pq.read_schema(path).names)
        except (pa.ArrowException, OSError) as err:
            raise InputError(path, f"cannot read Parquet file: {err}") from None
    else:
        names = tables.header_fields(path, head)
    daily = "date" in names
    time_column = "date" if daily else "timestamp"
    for col in ("site", time_column, "rh_percent"):
        if col not in names:
            raise InputError(path, f"missing column {col!r} (network weather needs "
                             "site,date,rh_percent or site,timestamp,rh_percent)",
                             line=1, column=col)
    source = tables.open_table(path, ("site", time_column, "rh_percent"), "weather", lenient,
                            parquet_columns=("site", time_column, "rh_percent"))
    table = source.table
    n = table.num_rows
    rh_arr = tables.as_array(table["rh_percent"])
    try:
        site, checks = site_checks(tables.as_array(table["site"]))
        rh, rh_checks = tables.numeric_column(rh_arr, "rh_percent", positive=False,
                                           allow_missing=True)
        rh, clipped, range_check = humidity.rh_checks(rh, "rh_percent", tables.text_at(rh_arr))
        rh_checks.append(range_check)
        time_arr = tables.as_array(table[time_column])
        instant = np.zeros(n, dtype=np.int64)
        wall = np.zeros(n, dtype=np.int64)
        twice = np.zeros(n, dtype=bool)
        if daily:
            day, time_checks = wx.date_column(time_arr)
        else:
            day = np.zeros(n, dtype=np.int64)
            time_checks = []
            site_ok = ~(checks[0].bad | checks[1].bad)
            for s in sorted({str(v) for v in site[site_ok]}):
                rows = np.flatnonzero(site_ok & (site == s))
                info: dict = {}
                sub_day, sub_checks = timestamps.timestamp_column(time_arr.take(pa.array(rows)),
                                                              zone_of(s), instants=info)
                day[rows] = sub_day
                instant[rows], wall[rows], twice[rows] = (info["ns"], info["wall"],
                                                          info["resolved"])
                time_checks += [scatter_by_site(c, rows, n) for c in sub_checks]
    except tables.ColumnError as err:
        raise InputError(path, err.message, column=err.column) from None
    good = tables.apply_checks(source, checks + time_checks + rh_checks, lenient)
    by_site: dict[str, humidity.DailyHumidity] = {}
    n_unused = 0
    site_text = site.astype(str)
    for s in sorted({str(v) for v in site_text[good]}):
        mine = site_text == s
        usable = np.flatnonzero(good & mine & ~np.isnan(rh))
        frame = pd.DataFrame({"date": (tables.EPOCH + day[usable]).astype("datetime64[ns]"),
                              "rh_percent": rh[usable]})
        before = len(source.rejects)
        n_merged, too_few, notes, kept = 0, np.zeros(0), (), None
        if daily:
            frame["line"] = (source.locations(usable) if usable.size
                             else np.zeros(0, np.int64))
            frame = tables.check_daily_duplicates(path, frame, lenient, source.rejects)
            frame = frame.drop(columns="line")
        else:  # the one rule of every sub-daily reader (squeal.io.humidity)
            shown = tables.text_at(time_arr)
            readings = humidity.Readings(
                day=day[usable], instant=instant[usable],
                hour=np.mod(wall[usable], tables.NS_PER_DAY) / 3.6e12, rh=rh[usable],
                line=source.locations(usable) if usable.size else np.zeros(0, np.int64),
                when=[shown(int(i)) for i in usable], comparable=~twice[usable])
            frame, n_merged, too_few, kept = humidity.sub_daily_means(
                path, readings, lenient, min_readings, source.rejects)
            notes = (humidity.too_few_note(too_few, min_readings),) if too_few.size else ()
        unused = int((good & mine & np.isnan(rh)).sum())
        n_unused += unused
        by_site[s] = humidity.DailyHumidity(
            days=frame.sort_values("date").reset_index(drop=True),
            source_format="daily" if daily else "sub-daily", n_rows_read=int(mine.sum()),
            n_rows_unused=unused,
            rejects=tables.rejects_table(source.rejects[before:]), notes=notes,
            n_repeats_merged=n_merged, n_clipped=int((clipped & good & mine).sum()),
            n_days_too_few=int(too_few.size), readings=kept)
    return NetworkWeather(by_site=by_site, source_format="daily" if daily else "sub-daily",
                          n_rows_read=n + len(source.skipped_lines), n_rows_unused=n_unused,
                          rejects=tables.rejects_table(source.rejects))


def read_network_weather(paths: Sequence, sites: Sequence[str], zone_of,
                         lenient: bool = False,
                         min_readings: int = DEFAULT_MIN_READINGS) -> NetworkWeather:
    """Weather of a network from ``--weather``: a table with a ``site`` column, a folder of
    ``site=<id>/`` folders of weather files (any format the one-site reader detects), or --
    for a network of one site -- that site's own weather file(s)."""
    paths = [Path(p) for p in paths]
    if len(paths) == 1 and paths[0].is_dir():
        root = paths[0]
        by_site = {}
        parts = []
        for folder in sorted(root.glob("site=*")):
            s = folder.name[len("site="):]
            problem = nw.check_site_id(s)
            if problem:
                raise InputError(folder, problem)
            files = sorted(p for p in folder.rglob("*") if p.is_file()
                           and not p.name.startswith((".", "_")))
            if not files:
                continue
            by_site[s] = wx.read_weather(files, zone_of(s), lenient,
                                         min_readings=min_readings)
            parts.append(by_site[s])
        if not by_site:
            raise InputError(root, "no site=<id> folder with weather files in this folder")
        return NetworkWeather(
            by_site=by_site,
            source_format="+".join(sorted({p.source_format for p in parts})),
            n_rows_read=sum(p.n_rows_read for p in parts),
            n_rows_unused=sum(p.n_rows_unused for p in parts),
            rejects=pd.concat([p.rejects for p in parts], ignore_index=True)
            if any(len(p.rejects) for p in parts) else tables.empty_rejects())
    with_site = [_has_site_column(p) for p in paths]
    if all(with_site):
        if len(paths) == 1:
            return read_site_weather(paths[0], zone_of, lenient, min_readings)
        return _merged([(p, read_site_weather(p, zone_of, lenient, min_readings))
                        for p in paths], lenient, min_readings)
    if any(with_site):
        plain = paths[with_site.index(False)]
        raise InputError(plain, "no 'site' column, while other --weather tables have one "
                         "(give every site's weather as site,date,rh_percent)")
    if len(sites) != 1:
        raise InputError(paths[0], f"no 'site' column, but the passes hold {len(sites)} sites "
                         "(give site,date,rh_percent or a folder of site=<id>/ folders)")
    (only,) = sites
    w = wx.read_weather(paths if len(paths) > 1 else paths[0], zone_of(only), lenient,
                        min_readings=min_readings)
    return NetworkWeather(by_site={only: w}, source_format=w.source_format,
                          n_rows_read=w.n_rows_read, n_rows_unused=w.n_rows_unused,
                          rejects=w.rejects)


def _merged(parts: list[tuple[Path, NetworkWeather]], lenient: bool,
            min_readings: int = DEFAULT_MIN_READINGS) -> NetworkWeather:
    """Several weather tables with a ``site`` column (e.g. one per year) as one: per site, a
    date two tables give with different RH is a conflict (as for one site's files,
    :func:`squeal.io.tables.check_daily_duplicates`); identical repeats are merged. Sub-daily
    tables: each site's readings of all tables are averaged per local day together (a day
    split over two tables keeps every reading; a reading repeated in another table follows the
    one rule for repeats, :mod:`squeal.io.humidity`)."""
    by_site: dict[str, humidity.DailyHumidity] = {}
    extra: list = []  # lenient: the conflicting dates, one reject per table
    for site in sorted({s for _, part in parts for s in part.by_site}):
        mine = [(p, part.by_site[site]) for p, part in parts if site in part.by_site]
        if len(mine) == 1:
            by_site[site] = mine[0][1]
            continue
        rejects = [tuple(r) for _, d in mine for r in d.rejects.itertuples(index=False)]
        before = len(rejects)
        n_merged = sum(d.n_repeats_merged for _, d in mine)
        if all(d.readings is not None for _, d in mine):  # sub-daily: a day's readings together
            kept, n_cross = humidity.resolve_repeats(
                None, humidity.Readings.concat([(p, d.readings) for p, d in mine]), lenient,
                rejects)
            days, too_few = humidity.daily_means(kept, min_readings)
            n_merged += n_cross
            n_too_few = int(too_few.size)
            notes = (humidity.too_few_note(too_few, min_readings),) if n_too_few else ()
        else:
            frames = [d.days.assign(line=np.nan, file=str(p)) for p, d in mine]
            try:
                days = tables.check_daily_duplicates(
                    None, pd.concat(frames, ignore_index=True), lenient, rejects)
            except InputError:
                raise
            except SquealError as err:
                raise SquealError(f"site {site}: {err}") from None
            n_too_few = sum(d.n_days_too_few for _, d in mine)
            notes = tuple(dict.fromkeys(n for _, d in mine for n in d.notes))
        extra += rejects[before:]
        by_site[site] = humidity.DailyHumidity(
            days=days.sort_values("date")[["date", "rh_percent"]].reset_index(drop=True),
            source_format=mine[0][1].source_format,
            n_rows_read=sum(d.n_rows_read for _, d in mine),
            n_rows_unused=sum(d.n_rows_unused for _, d in mine),
            rejects=tables.rejects_table(rejects), notes=notes, n_repeats_merged=n_merged,
            n_clipped=sum(d.n_clipped for _, d in mine), n_days_too_few=n_too_few)
    frames = [part.rejects for _, part in parts if len(part.rejects)]
    if extra:
        frames.append(tables.rejects_table(extra))
    return NetworkWeather(
        by_site=by_site,
        source_format="+".join(sorted({part.source_format for _, part in parts})),
        n_rows_read=sum(part.n_rows_read for _, part in parts),
        n_rows_unused=sum(part.n_rows_unused for _, part in parts),
        rejects=pd.concat(frames, ignore_index=True) if frames else tables.empty_rejects())


def _has_site_column(path: Path) -> bool:
    head = tables.sniff(path, "weather")
    if tables.is_parquet(head):
        try:
            return "site" in pq.read_schema(path).names
        except (pa.ArrowException, OSError):
            return False
    if wx.detect_weather_format(path) != "generic":
        return False
    return "site" in tables.header_fields(path, head)
