"""Weather: daily mean relative humidity per local calendar day, from every weather format.

*weather* -- one of (detected from the file's content by :func:`detect_weather_format`; also in
``data/README.md``):

- daily: ``date`` (``YYYY-MM-DD``, a local calendar day) and ``rh_percent`` [%];
- sub-daily: ``timestamp`` (as for passes, :mod:`squeal.io.timestamps`) and ``rh_percent``,
  averaged per local day of the site's zone; the times may be written in a zone of their own
  (a station on standard time all year: ``text_tz``, e.g. ``+10:00``);
- either of those under a vendor's own column names and layouts (a format file,
  :class:`squeal.io.formats.WeatherFormat`);
- the two file layouts in which the Australian Bureau of Meteorology (BoM) most often hands out
  humidity (:mod:`squeal.io.bom`).

Every reader applies one humidity tolerance, and every sub-daily reader one rule for repeated
observations and for enough readings in a day (:mod:`squeal.io.humidity`). A table with a
``site`` column holding two sites is refused (a network's weather is read by
:mod:`squeal.io.engines.network_weather`).

:func:`read_weather` reads one or more files of any of these formats. With ``lenient=True`` a
malformed row is set aside in ``rejects`` instead of stopping (the engine of
:mod:`squeal.io.tables`). The synthetic humidity climate of the stand-in campaign lives in
:mod:`squeal.studies.synthetic`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from squeal.errors import InputError, SquealError
from squeal.io import manifest
from squeal.io.bom import (
    AWS_RH,
    is_bom_daily_observations,
    is_bom_half_hourly,
    read_bom_daily_observations,
    read_bom_half_hourly,
)
from squeal.io.formats import PassesFormat, WeatherFormat
from squeal.io.humidity import (
    TOO_FEW_MARK,
    DailyHumidity,
    Readings,
    daily_means,
    resolve_repeats,
    rh_checks,
    sub_daily_means,
    too_few_note,
)
from squeal.io.inputs import DEFAULT_MIN_READINGS
from squeal.io.passes import (
    BY_SITE_HINT,
    ONE_AT_A_TIME_HINT,
    FirstSite,
    one_site_check,
    time_array,
)
from squeal.io.tables import (
    EPOCH,
    NS_PER_DAY,
    NS_RANGE,
    YEAR_RANGE,
    Check,
    ColumnError,
    ColumnTypeError,
    apply_checks,
    as_array,
    check_daily_duplicates,
    column_names,
    empty_rejects,
    is_parquet,
    null_mask,
    numeric_column,
    open_table,
    shown_path,
    sniff,
    text_at,
    trimmed_text,
)
from squeal.io.timestamps import check_time_zone, parse_with_format, timestamp_column

# --------------------------------------------------------------------------------------------
# Generic daily and sub-daily weather, and every format together
# --------------------------------------------------------------------------------------------

def _read_generic_weather(path: Path, tz: str | None, lenient: bool, fmt: WeatherFormat,
                          text_tz: str | None, min_readings: int,
                          seen: FirstSite | None) -> DailyHumidity:
    names = column_names(path, "weather")
    rh_name = fmt.rh_percent
    if rh_name not in names:
        raise InputError(path, f"missing column {rh_name!r} (weather needs date + rh_percent, "
                         "timestamp + rh_percent, or a BoM file; or give --weather-format)",
                         line=1, column=rh_name)
    if fmt.date is not None or fmt.timestamp is not None:
        daily = fmt.date is not None
        time_columns = (fmt.date,) if daily else fmt.timestamp
    else:
        daily = "date" in names
        if not daily and "timestamp" not in names:
            raise InputError(path, "missing column 'date' (or 'timestamp' for sub-daily "
                             "weather)", line=1, column="date")
        time_columns = ("date",) if daily else ("timestamp",)
    site = "site" if "site" in names else None
    wanted = {*time_columns, rh_name, *([site] if site else [])}
    source = open_table(path, (*time_columns, rh_name), "weather", lenient,
                        parquet_columns=[c for c in names if c in wanted])
    table = source.table
    rh_arr = as_array(table[rh_name])
    info: dict = {}
    time_fmt = PassesFormat(timestamp=time_columns)
    try:
        rh, checks = numeric_column(rh_arr, rh_name, positive=False, allow_missing=True)
        rh, clipped, range_check = rh_checks(rh, rh_name, text_at(rh_arr))
        checks.append(range_check)
        time_arr = time_array(table, time_fmt)
        if daily:
            day, date_checks = date_column(time_arr, time_fmt.timestamp_name,
                                            fmt.timestamp_format)
        else:
            day, date_checks = timestamp_column(time_arr, tz, column=time_fmt.timestamp_name,
                                                instants=info, text_tz=fmt.tz or text_tz,
                                                fmt=fmt.timestamp_format)
        if site is not None:
            date_checks.append(one_site_check(source, site, seen, BY_SITE_HINT
                                              if fmt.path is None else ONE_AT_A_TIME_HINT))
    except ColumnError as err:
        raise InputError(path, err.message, column=err.column) from None
    good = apply_checks(source, date_checks + checks, lenient)
    usable = good & ~np.isnan(rh)
    rows = np.flatnonzero(usable)
    n_merged = n_too_few = 0
    notes: tuple[str, ...] = ()
    kept = None
    if daily:
        frame = pd.DataFrame({"date": (EPOCH + day[rows]).astype("datetime64[ns]"),
                              "rh_percent": rh[rows]})
        frame["line"] = source.locations(rows) if rows.size else np.zeros(0, np.int64)
        frame = check_daily_duplicates(path, frame, lenient, source.rejects)
        frame = frame.drop(columns="line")
    else:
        shown = text_at(as_array(time_arr))
        readings = Readings(day=day[rows], instant=info["ns"][rows],
                            hour=np.mod(info["wall"][rows], NS_PER_DAY) / 3.6e12, rh=rh[rows],
                            line=source.locations(rows) if rows.size else np.zeros(0, np.int64),
                            when=[shown(int(i)) for i in rows],
                            comparable=~info["resolved"][rows])
        frame, n_merged, too_few, kept = sub_daily_means(path, readings, lenient,
                                                         min_readings, source.rejects,
                                                         column=rh_name)
        n_too_few = int(too_few.size)
        if n_too_few:
            notes = (too_few_note(too_few, min_readings),)
    frame = frame.sort_values("date").reset_index(drop=True)
    rejects = pd.DataFrame(source.rejects, columns=empty_rejects().columns)
    return DailyHumidity(days=frame, source_format="daily" if daily else "sub-daily",
                         n_rows_read=table.num_rows + len(source.skipped_lines),
                         n_rows_unused=int((good & np.isnan(rh)).sum()), rejects=rejects,
                         notes=notes, n_repeats_merged=n_merged,
                         n_clipped=int((clipped & usable).sum()), n_days_too_few=n_too_few,
                         readings=kept)


def date_column(arr: pa.Array, column: str = "date", fmt: str | None = None):
    """Calendar day (int days since 1970-01-01) of each ``date`` cell, and the checks; ``fmt``
    a strptime layout of text dates (default ``YYYY-MM-DD``)."""
    shown = text_at(arr)
    n = len(arr)
    if fmt is not None and (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        text, missing = trimmed_text(arr)
        ns, _, bad, far = parse_with_format(text, missing, fmt)
        return np.floor_divide(ns, NS_PER_DAY), [
            Check(column, missing, lambda i: "date is missing", shown),
            Check(column, bad, lambda i: (
                f"cannot parse date {shown(i)!r} with timestamp_format {fmt!r}"), shown),
            Check(column, far, lambda i: (
                f"date {shown(i)} is outside the years {YEAR_RANGE[0]}-{YEAR_RANGE[1]}"),
                shown)]
    if pa.types.is_date(arr.type) or pa.types.is_timestamp(arr.type):
        missing = null_mask(arr)
        days = np.asarray(pc.fill_null(arr.cast(pa.date32()), 0).cast(pa.int32()).to_numpy(),
                          np.int64)
        bad = np.zeros(n, dtype=bool)
    elif pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type):
        text, missing = trimmed_text(arr)
        try:
            filled = pc.if_else(pa.array(missing), pa.scalar("1970-01-01"), text)
            days = np.asarray(pc.cast(filled, pa.date32()).cast(pa.int32()).to_numpy(
                zero_copy_only=False), np.int64)
            lengths = np.asarray(pc.utf8_length(filled).to_numpy(zero_copy_only=False))
            bad = lengths != 10
        except pa.ArrowInvalid:
            series = pd.Series(np.asarray(text.to_numpy(zero_copy_only=False), dtype=object))
            parsed = pd.to_datetime(series, format="%Y-%m-%d", errors="coerce")
            bad = parsed.isna().to_numpy() & ~missing
            days = np.floor_divide(parsed.fillna(pd.Timestamp(0)).astype("datetime64[ns]")
                                   .to_numpy().astype(np.int64), NS_PER_DAY)
    else:
        raise ColumnTypeError(column, arr.type, "YYYY-MM-DD text or a date column")
    first, last = (int(v) // NS_PER_DAY for v in NS_RANGE)
    outside = ~missing & ~bad & ((days < first) | (days > last))
    days = np.where(outside, 0, days)
    return days, [
        Check(column, missing, lambda i: "date is missing", shown),
        Check(column, bad & ~missing,
              lambda i: f"not a calendar date YYYY-MM-DD: {shown(i)!r}", shown),
        Check(column, outside, lambda i: (
            f"date {shown(i)} is outside the years {YEAR_RANGE[0]}-{YEAR_RANGE[1]}"), shown),
    ]


def has_times(path, fmt: WeatherFormat | None = None) -> bool:
    """Whether a weather file holds readings at times of day (sub-daily: a plain table with a
    time column, a BoM half-hourly file), rather than one value a day; from its header only."""
    kind = detect_weather_format(path)
    if kind != "generic":
        return kind == "bom-half-hourly"
    fmt = fmt or WeatherFormat()
    if fmt.timestamp is not None or fmt.date is not None:
        return fmt.timestamp is not None
    return "date" not in column_names(path, "weather")


def detect_weather_format(path) -> str:
    """``"bom-daily-observations"``, ``"bom-half-hourly"`` or ``"generic"`` (daily/sub-daily)."""
    path = Path(path)
    head = sniff(path, "weather")
    if is_parquet(head) or b"\x00" in head:
        return "generic"
    text = head.decode("cp1252", errors="replace")
    if is_bom_daily_observations(text[:4000]):
        return "bom-daily-observations"
    if is_bom_half_hourly(text):
        return "bom-half-hourly"
    return "generic"


def read_weather(weather_path, tz: str | None = None,
                 lenient: bool = False, rail_temperature=None, fmt: WeatherFormat | None = None,
                 text_tz: str | None = None,
                 min_readings: int = DEFAULT_MIN_READINGS,
                 site: FirstSite | None = None) -> DailyHumidity:
    """Daily mean relative humidity per local calendar day from one or more weather files.

    ``weather_path`` is a path or a sequence of paths (e.g. one BoM monthly file each); their
    formats are detected one by one. A date given by two files with different values is a
    conflict, like a date repeated within one file. With ``rail_temperature``
    (a :class:`squeal.physics.railtemperature.RailTemperatureAssumption`) every file must be a BoM
    half-hourly file and the RH is that at the rail surface (:func:`read_bom_half_hourly`).
    ``fmt`` (:class:`squeal.io.formats.WeatherFormat`) names a plain table's columns and layout;
    ``text_tz`` is the zone naive weather times are written in (the format's ``tz`` wins; by
    default ``tz``, the site's, which defines the days); ``min_readings`` the fewest
    sub-daily readings of a day for its mean (:mod:`squeal.io.humidity`); ``site``, the site
    the passes named (:class:`squeal.io.passes.FirstSite`): a ``site`` column of any file must
    name that one, or one site in every file. Every file is checked
    against a campaign manifest beside it first (:func:`squeal.io.manifest.expected_rows`).

    Returns
    -------
    squeal.io.weather.DailyHumidity
        ``days`` with columns ``date`` and ``rh_percent``.
    """
    tz = check_time_zone(tz)
    text_tz = check_time_zone(text_tz)
    fmt = fmt or WeatherFormat()
    site = FirstSite() if site is None else site
    paths = [weather_path] if isinstance(weather_path, (str, Path)) else list(weather_path)
    if not paths:
        raise SquealError("no weather file given")
    parts = []
    for p in paths:
        p = Path(p)
        kind = detect_weather_format(p)
        manifest.expected_rows(p)
        rail_mode = rail_temperature is not None
        if rail_mode and kind != "bom-half-hourly":
            raise InputError(p, f"RH at the rail needs BoM half-hourly files (air temperature "
                             f"with each observation); this is {kind} weather")
        if kind == "bom-daily-observations":
            part = read_bom_daily_observations(p, lenient)
        elif kind == "bom-half-hourly":
            part = read_bom_half_hourly(p, tz, lenient, rail_temperature=rail_temperature,
                                        text_tz=fmt.tz or text_tz, min_readings=min_readings)
        else:
            part = _read_generic_weather(p, tz, lenient, fmt, text_tz, min_readings, site)
        parts.append((p, part))
    if len(parts) == 1:
        return parts[0][1]
    rejects = [tuple(r) for _, part in parts for r in part.rejects.itertuples(index=False)]
    pooled = _pooled_readings(parts, lenient, rejects, fmt.rh_percent, min_readings)
    frames = []
    for label, days_of in [(str(p), part.days) for p, part in parts if part.readings is None
                           or part.source_format not in pooled] + [
                               (", ".join(pool.files), pool.days) for pool in pooled.values()]:
        frame = days_of.copy()
        frame["line"] = np.nan  # a daily value's line is its file's business, checked there
        frame["file"] = label
        frames.append(frame)
    days = check_daily_duplicates(None, pd.concat(frames, ignore_index=True), lenient, rejects)
    keep = ["date", "rh_percent"] + (["n_readings"] if "n_readings" in days.columns else [])
    days = days.sort_values("date")[keep].reset_index(drop=True)
    if "n_readings" in days.columns:  # a daily file beside sub-daily ones: no count
        days["n_readings"] = days["n_readings"].fillna(0).astype(np.int64)
    formats = sorted({pt.source_format for _, pt in parts})
    observed = [pt.observations for _, pt in parts if pt.observations is not None]
    return DailyHumidity(
        days=days, source_format="+".join(formats),
        n_rows_read=sum(pt.n_rows_read for _, pt in parts),
        n_rows_unused=sum(pt.n_rows_unused for _, pt in parts),
        rejects=pd.DataFrame(rejects, columns=empty_rejects().columns),
        observations=(pd.concat(observed, ignore_index=True).sort_values("time", kind="stable")
                      .reset_index(drop=True) if observed else None),
        notes=tuple(dict.fromkeys(
            [n for _, pt in parts for n in pt.notes
             if not (pt.source_format in pooled and TOO_FEW_MARK in n)]
            + [too_few_note(pool.too_few, min_readings) for pool in pooled.values()
               if pool.too_few.size])),
        n_repeats_merged=(sum(pt.n_repeats_merged for _, pt in parts)
                          + sum(pool.n_merged for pool in pooled.values())),
        n_clipped=sum(pt.n_clipped for _, pt in parts),
        n_days_too_few=(sum(pt.n_days_too_few for _, pt in parts
                            if pt.source_format not in pooled)
                        + sum(pool.too_few.size for pool in pooled.values())),
    )


@dataclass
class _Pool:
    """The sub-daily readings of several files of one layout, averaged per day together."""

    files: list[str]
    days: pd.DataFrame
    n_merged: int
    too_few: np.ndarray


def _pooled_readings(parts, lenient: bool, rejects: list, rh_name: str,
                     min_readings: int) -> dict[str, _Pool]:
    """Per sub-daily layout given by two or more files (plain tables; BoM half-hourly
    files), the daily means of all their readings together: a local day split over two files
    (monthly files cut on another clock than the site's days) keeps every reading, and a
    reading repeated in another file follows the one rule for repeats (merged when equal,
    refused or rejected when not)."""
    out = {}
    for layout, column in (("sub-daily", rh_name), ("bom-half-hourly", AWS_RH)):
        mine = [(p, pt.readings) for p, pt in parts
                if pt.readings is not None and pt.source_format == layout]
        if len(mine) < 2:
            continue
        kept, n_merged = resolve_repeats(None, Readings.concat(mine), lenient, rejects, column)
        days, too_few = daily_means(kept, min_readings)
        out[layout] = _Pool([shown_path(p) for p, _ in mine], days, n_merged, too_few)
    return out
