"""The Bureau of Meteorology's (BoM) two humidity layouts, read as daily mean humidity.

- :func:`read_bom_daily_observations` -- the "Daily Weather Observations" monthly CSV (product
  IDCJDW...): a few quoted preamble lines, then a header row beginning ``,"Date",...`` with the
  columns ``9am relative humidity (%)`` and ``3pm relative humidity (%)``; cp1252 encoded (the
  degree signs of the temperature columns). The day's mean is taken as the average of the 9 am
  and 3 pm readings, the only two the product holds. That average is *not* the 24-hour mean:
  RH peaks near dawn and bottoms out in mid-afternoon, so the 9am/3pm average sits somewhat
  below the true daily mean in a typical diurnal cycle. A day missing either reading has no
  daily mean.
- :func:`read_bom_half_hourly` -- the half-hourly automatic-weather-station files
  (``HM01X_Data_<station>_....txt``): one header row whose date-time column names contain
  commas of their own (``Year Month Day Hour Minutes in YYYY,MM,DD,HH24,MI format in Local
  time``), data rows starting ``hm,`` and ending ``#``, values padded with spaces, the column
  ``Relative humidity in percentage %`` followed by ``Quality of relative humidity``.
  Observations flagged W (wrong), S (suspect) or I (inconsistent) are dropped; Y, N, X and
  blank flags are kept. The day's mean follows :mod:`squeal.io.humidity`.

Both read values up to :data:`squeal.io.humidity.RH_TOLERANCE_PERCENT` above 100 % as 100 % and
reject larger ones, as every weather reader does.
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from squeal.errors import InputError
from squeal.io.humidity import (
    RH_TOLERANCE_PERCENT,
    DailyHumidity,
    Readings,
    rh_checks,
    sub_daily_means,
    too_few_note,
)
from squeal.io.inputs import DEFAULT_MIN_READINGS
from squeal.io.tables import (
    YEAR_RANGE,
    Check,
    Source,
    apply_checks,
    check_daily_duplicates,
    rejects_table,
)
from squeal.io.timestamps import local_day_wall_ns, naive_days

#: BoM column holding the 9 am reading of the Daily Weather Observations CSV.
DWO_RH_9AM = "9am relative humidity (%)"
#: BoM column holding the 3 pm reading of the Daily Weather Observations CSV.
DWO_RH_3PM = "3pm relative humidity (%)"
#: BoM column of relative humidity in the half-hourly AWS files.
AWS_RH = "Relative humidity in percentage %"
#: BoM column of the quality flag that follows :data:`AWS_RH`.
AWS_RH_QUALITY = "Quality of relative humidity"
#: BoM column of air temperature [degC] in the half-hourly AWS files, and its quality flag.
AWS_AIR_TEMPERATURE = "Air Temperature in degrees C"
AWS_AIR_TEMPERATURE_QUALITY = "Quality of air temperature"
#: BoM column of dew point temperature [degC] in the half-hourly AWS files, and its quality flag.
AWS_DEW_POINT = "Dew point temperature in degrees C"
AWS_DEW_POINT_QUALITY = "Quality of dew point temperature"
#: Quality flags whose observations are kept (BoM: Y quality controlled and acceptable,
#: N not quality controlled, X no quality information available; blank = no flag).
AWS_QUALITY_KEPT = frozenset({"Y", "N", "X", ""})
#: The one humidity tolerance of every reader (:data:`squeal.io.humidity.RH_TOLERANCE_PERCENT`).
BOM_RH_TOLERANCE_PERCENT = RH_TOLERANCE_PERCENT

_DATE_LIKE = re.compile(r"^\d{4}-\d{1,2}-\d{1,2}$")



def _decode_bom_text(path: Path, raw: bytes) -> str:
    if b"\x00" in raw:
        raise InputError(path, "binary data (NUL bytes), not a text weather file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        pass
    try:
        return raw.decode("cp1252")  # BoM's own encoding for the degree sign
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise InputError(path, "not a text file (bytes undecodable as UTF-8 or cp1252)",
                         line=line) from None


def is_bom_daily_observations(head_text: str) -> bool:
    """True when ``head_text`` (a file's start) looks like a BoM Daily Weather Observations CSV."""
    if head_text.lstrip('\ufeff"').startswith("Daily Weather Observations"):
        return True
    return DWO_RH_9AM in head_text and '"Date"' in head_text


def is_bom_half_hourly(head_text: str) -> bool:
    """True when ``head_text`` looks like a BoM half-hourly AWS data file."""
    first = head_text.lstrip("\ufeff").split("\n", 1)[0]
    return AWS_RH in first and first.startswith("hm")


def read_bom_daily_observations(path, lenient: bool = False) -> DailyHumidity:
    """Daily mean RH [%] from a BoM "Daily Weather Observations" CSV, as (9 am + 3 pm) / 2.

    The file may be one month as BoM serves it or several months concatenated (each with its
    own preamble and header). Preamble and other non-data lines are skipped; a data row is a row
    after a header whose ``Date`` field looks like ``YYYY-M-D``.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    lenient : bool
        Set malformed rows aside (in ``rejects``) instead of stopping at the first one.

    Returns
    -------
    DailyHumidity
        ``source_format == "bom-daily-observations"``.
    """
    path = Path(path)
    text = _decode_bom_text(path, path.read_bytes())
    header: list[str] | None = None
    data = []  # (line, fields, header width, index of Date, 9 am, 3 pm)
    for lineno, fields in _bom_records(path, text):
        if "Date" in fields and DWO_RH_9AM in fields:
            header = fields
            if DWO_RH_3PM not in header:
                raise InputError(path, f"missing column {DWO_RH_3PM!r}", line=lineno,
                                 column=DWO_RH_3PM)
            where = tuple(header.index(c) for c in ("Date", DWO_RH_9AM, DWO_RH_3PM))
            continue
        if header is None:
            continue  # preamble
        date_text = fields[where[0]].strip() if len(fields) > where[0] else ""
        if _DATE_LIKE.match(date_text):  # else a footer or note line
            data.append((lineno, fields, len(header), *where))
    if header is None:
        raise InputError(path, f"no header row with 'Date' and {DWO_RH_9AM!r} found")
    source = _line_source(path, [d[0] for d in data])
    shown = [",".join(d[1]).strip()[:80] for d in data]
    width = np.array([len(d[1]) for d in data], dtype=np.int64)
    expected = np.array([d[2] for d in data], dtype=np.int64)

    def field_of(k: int) -> pd.Series:
        return pd.Series([d[1][d[k]].strip() if len(d[1]) > d[k] else "" for d in data],
                         dtype=object)

    date_text = field_of(3)
    year = pd.to_numeric(date_text.str.slice(0, 4), errors="coerce").to_numpy()
    outside = (year < YEAR_RANGE[0]) | (year > YEAR_RANGE[1])
    dates = pd.to_datetime(date_text.where(~outside, "2000-1-1"), format="%Y-%m-%d",
                           errors="coerce")
    checks = [Check(None, width != expected, lambda i: (
        f"expected {expected[i]} fields, got {width[i]}"), lambda i: shown[i])]
    checks += [
        Check("Date", dates.isna().to_numpy() & ~outside,
              lambda i: f"not a calendar date: {date_text[i]!r}", lambda i: shown[i]),
        Check("Date", outside, lambda i: (f"date {date_text[i]} is outside the years "
                                          f"{YEAR_RANGE[0]}-{YEAR_RANGE[1]}"),
              lambda i: shown[i]),
    ]
    rh9, clipped9, checks9 = _rh_readings(field_of(4), DWO_RH_9AM, shown)
    rh3, clipped3, checks3 = _rh_readings(field_of(5), DWO_RH_3PM, shown)
    good = apply_checks(source, checks + checks9 + checks3, lenient)
    usable = good & ~np.isnan(rh9) & ~np.isnan(rh3)
    n_clipped = int((good & clipped9).sum() + (good & clipped3).sum())
    days = pd.DataFrame({"date": dates[usable].to_numpy().astype("datetime64[ns]"),
                         "rh_percent": 0.5 * (rh9[usable] + rh3[usable]),
                         "line": source.locations(np.flatnonzero(usable))})
    days = check_daily_duplicates(path, days, lenient, source.rejects).drop(columns="line")
    return DailyHumidity(days=days, source_format="bom-daily-observations",
                         n_rows_read=len(data), n_rows_unused=int((good & ~usable).sum()),
                         rejects=rejects_table(source.rejects), n_clipped=n_clipped)


def _bom_records(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """(line, fields) of every non-empty CSV record of a BoM text file; lines as everywhere
    (:func:`squeal.io.tables.csv_records`: LF, CRLF or a lone CR ends a line)."""
    reader = csv.reader(io.StringIO(text, newline=""))
    out, before = [], 0
    try:
        for fields in reader:
            if fields and any(f.strip() for f in fields):
                out.append((before + 1, fields))
            before = reader.line_num
    except csv.Error as err:
        raise InputError(path, f"cannot read the file as CSV: {err}", line=before + 1) from None
    return out


def _line_source(path: Path, lines) -> Source:
    """A :class:`~squeal.io.tables.Source` of rows already located by line, for the engine."""
    lines = np.asarray(lines, dtype=np.int64)
    source = Source(path, "csv", pa.table({"line": pa.array(lines)}), ["line"])
    source._lines = lines
    return source


def _rh_readings(text: pd.Series, column: str, shown: list[str]):
    """BoM RH readings [%] of one column: NaN when empty, 100 when just above 100 (the one
    tolerance, :func:`squeal.io.humidity.rh_checks`), the mask of those, and the checks."""
    values = pd.to_numeric(text.where(text != "", None), errors="coerce").to_numpy(float)
    not_number = np.isnan(values) & (text != "").to_numpy()
    with np.errstate(invalid="ignore"):
        values = np.where(np.isinf(values), 1e9, values)  # out of range, not a missing value
    rh, clipped, range_check = rh_checks(values, column, lambda i: text.iloc[i])
    range_check.value = lambda i: shown[i]
    return rh, clipped, [
        Check(column, not_number, lambda i: f"relative humidity is not a number: {text[i]!r}",
              lambda i: shown[i]), range_check]


def _aws_time_groups(header: list[str]) -> dict[str, int]:
    """Index of the YYYY column of each date-time group, keyed 'local', 'standard' or 'utc'."""
    groups = {}
    for i, name in enumerate(header):
        if name.strip().startswith("Year Month Day Hour") and i + 4 < len(header):
            last = header[i + 4].lower()
            if "standard" in last:
                groups["standard"] = i
            elif "universal" in last or "utc" in last:
                groups["utc"] = i
            elif "local time" in last:
                groups["local"] = i
    return groups


def _standard_offset(tz: str) -> pd.Timedelta:
    """The standard-time (no daylight saving) UTC offset of zone ``tz``."""
    stamps = pd.DatetimeIndex(["2001-01-15", "2001-07-15"]).tz_localize(tz)
    offsets = [s.utcoffset() for s in stamps]
    return pd.Timedelta(min(offsets))


def read_bom_half_hourly(path, tz: str | None = None, lenient: bool = False,
                         rail_temperature=None, text_tz: str | None = None,
                         min_readings: int = DEFAULT_MIN_READINGS) -> DailyHumidity:
    """Daily mean RH [%] from a BoM half-hourly AWS file, averaging each local calendar day.

    The file's date-time columns (``... in Local time``, ``... in Local standard time``,
    ``... in Universal coordinated time``) are checked field by field: an hour outside 0-23, a
    minute outside 0-59 or a day that is no calendar date is a bad row, and so is a row whose
    local and standard times disagree (by other than the zone's daylight saving shift at that
    instant; without a zone, by other than 0, 30 or 60 minutes). The instant of an observation
    comes from its UTC columns, else its standard time (UTC + the station zone's standard
    offset), else its local time in the station's zone; its day and clock hour are those of
    the site's zone ``tz``. The station's zone is ``text_tz`` (default ``tz``). Without any
    zone, the day is the date of the local (else the standard-time) columns.

    The day's mean follows the rules of :mod:`squeal.io.humidity` (repeats at one instant merged,
    conflicting ones refused; at least ``min_readings`` readings spread over the day).

    Parameters
    ----------
    path : str or Path
        The data file.
    tz : str, optional
        Zone of the site (an IANA name, e.g. ``"Australia/Adelaide"``, or a fixed offset).
    lenient : bool
        Set malformed rows aside (in ``rejects``) instead of stopping at the first one.
    rail_temperature : squeal.physics.railtemperature.RailTemperatureAssumption, optional
        With a value (any object with its methods: the reader applies the physics it is given
        and imports none), the day's mean is of the RH *at the rail surface*: each observation's
        air RH carried to a rail at the temperature the assumption gives for its air
        temperature and local clock hour (:func:`squeal.physics.railtemperature.rail_temperature_c`)
        by :func:`squeal.physics.psychrometrics.surface_relative_humidity_percent`, capped at 100 %
        where the rail is below the dew point (condensation). The file's
        :data:`AWS_AIR_TEMPERATURE` column is then required; an observation without a usable
        air temperature (empty, or flagged W/S/I) is unused, one that is not a number or
        outside the Magnus form's range (air or rail) is a bad row, and so is a dew point
        that is not a number. ``source_format`` then says so and counts the condensing
        observations, and ``observations`` holds every observation used.
    text_tz : str, optional
        Zone of the station's clock, when it differs from the site's.
    min_readings : int
        Fewest readings of a day for its mean (:func:`squeal.io.humidity.sub_daily_means`).
    """
    path = Path(path)
    text = _decode_bom_text(path, path.read_bytes())
    records = _bom_records(path, text)
    if not records:
        raise InputError(path, "file is empty")
    header = [h.strip() for h in records[0][1]]
    if AWS_RH not in header:
        raise InputError(path, f"missing column {AWS_RH!r}", line=1, column=AWS_RH)
    i_rh = header.index(AWS_RH)
    i_q = header.index(AWS_RH_QUALITY) if AWS_RH_QUALITY in header else None
    groups = _aws_time_groups(header)
    if not groups:
        raise InputError(path, "no 'Year Month Day Hour Minutes in YYYY,MM,DD,HH24,MI' columns",
                         line=1)
    body = records[1:]
    if not body:
        raise InputError(path, "no data rows after the header")
    records = [fields for _, fields in body]
    source = _line_source(path, [n for n, _ in body])
    shown = [",".join(fields).strip()[:80] for fields in records]
    wrong_width = np.array([len(r) for r in records]) != len(header)
    table = pd.DataFrame([r if len(r) == len(header) else [""] * len(header) for r in records],
                         dtype=object).apply(lambda s: s.str.strip())
    station = text_tz or tz
    if "utc" in groups and "local" not in groups and "standard" not in groups \
            and station is None:
        raise InputError(path, "only UTC times in this file: give the site's time zone")
    clock = {k: _clock(table, i0, wrong_width) for k, i0 in groups.items()}
    wall, instant, comparable = _observation_times(clock, station, tz or station)
    first_group = header[min(groups.values())]
    clock_checks = [(bad, header[groups[k]], reason) for k, (_, bad, reason) in clock.items()]
    contradiction, why = _local_standard_contradiction(clock, station)
    quality = (table.iloc[:, i_q].fillna("") if i_q is not None  # no flag column: no flags
               else pd.Series("", index=table.index))
    rh_text = table.iloc[:, i_rh].fillna("")
    rh = pd.to_numeric(rh_text.where(rh_text != "", None), errors="coerce").to_numpy(float)
    rh, clipped, range_check = rh_checks(rh, AWS_RH, lambda j: rh_text.iloc[j])
    checks = [  # (rows, column, reason of row j), first failing check of a row wins
        (wrong_width, None, lambda j: f"expected {len(header)} fields, got {len(records[j])}"),
        *clock_checks,
        (contradiction, first_group, why),
        (np.isnan(rh) & (rh_text != "").to_numpy(), AWS_RH,
         lambda j: f"relative humidity is not a number: {rh_text.iloc[j]!r}"),
        (range_check.bad, AWS_RH, range_check.reason),
    ]
    clock_hour = np.where(np.isnan(wall), 0.0, np.mod(wall, 86_400.0) / 3600.0)
    if rail_temperature is not None:
        t_air, t_usable, t_dew, t_checks = _air_temperature_checks(path, header, table,
                                                                   rail_temperature,
                                                                   clock_hour)
        checks += t_checks
    rejected = ~apply_checks(source, [Check(column, bad, reason, lambda j: shown[j])
                                      for bad, column, reason in checks], lenient)
    keep = ~rejected & ~np.isnan(rh) & quality.isin(AWS_QUALITY_KEPT).to_numpy()
    source_format = "bom-half-hourly"
    observations, notes = None, ()
    time = (np.where(np.isnan(wall), 0, wall) * 1e9).astype(np.int64).astype("datetime64[ns]")
    if rail_temperature is not None:
        air_rh = rh
        source_format += ", RH at the rail surface"
        rh, keep, t_rail, notes = _rail_surface_rh(path, rh, keep & t_usable, t_air,
                                                   clock_hour, rail_temperature)
        observations = pd.DataFrame({
            "time": time[keep], "air_temperature_c": t_air[keep], "dew_point_c": t_dew[keep],
            "air_rh_percent": air_rh[keep], "rail_temperature_c": t_rail[keep],
            "rh_percent": rh[keep]})
    rows = np.flatnonzero(keep)
    readings = Readings(day=np.floor_divide(wall[rows], 86_400.0).astype(np.int64),
                        instant=instant[rows], hour=clock_hour[rows], rh=rh[rows],
                        line=source.locations(rows), when=[
                            f"{t.astype('datetime64[m]')}".replace("T", " ") for t in time[rows]],
                        comparable=comparable[rows])
    days, n_merged, too_few, kept = sub_daily_means(path, readings, lenient, min_readings,
                                                    source.rejects, column=AWS_RH)
    if too_few.size:
        notes = (*notes, too_few_note(too_few, min_readings))
    return DailyHumidity(days=days, source_format=source_format,
                         n_rows_read=len(table), n_rows_unused=int((~keep & ~rejected).sum()),
                         rejects=rejects_table(source.rejects), observations=observations,
                         notes=notes, n_repeats_merged=n_merged,
                         n_clipped=int((clipped & keep).sum()), n_days_too_few=int(too_few.size),
                         readings=kept)


def _clock(table: pd.DataFrame, i0: int, skip: np.ndarray):
    """The wall-clock time [s since 1970, naive] of one date-time group (YYYY, MM, DD, HH24,
    MI columns from ``i0``), the rows whose fields are no clock reading, and its reason."""
    parts = table.iloc[:, i0:i0 + 5].apply(pd.to_numeric, errors="coerce")
    parts.columns = ["year", "month", "day", "hour", "minute"]
    values = parts.to_numpy(float)
    with np.errstate(invalid="ignore"):
        whole = np.all(np.isfinite(values) & (values == np.round(values)), axis=1)
        in_range = ((values[:, 1] >= 1) & (values[:, 1] <= 12) & (values[:, 2] >= 1)
                    & (values[:, 2] <= 31) & (values[:, 3] >= 0) & (values[:, 3] <= 23)
                    & (values[:, 4] >= 0) & (values[:, 4] <= 59)
                    & (values[:, 0] >= YEAR_RANGE[0]) & (values[:, 0] <= YEAR_RANGE[1]))
    # digits only: "1e1", "+5" or "12.0" are numbers but no clock field the Bureau writes
    digits = table.iloc[:, i0:i0 + 5].apply(
        lambda c: c.astype(str).str.strip().str.fullmatch(r"[0-9]+").fillna(False)).to_numpy(
        bool).all(axis=1)
    ok = whole & in_range & digits & ~skip
    when = pd.to_datetime(parts.where(pd.Series(ok, index=parts.index), axis=0),
                          errors="coerce")
    bad = ~skip & when.isna().to_numpy()
    seconds = np.where(bad | skip, np.nan, when.to_numpy().astype("datetime64[s]")
                       .astype(np.int64).astype(float))
    fields = table.iloc[:, i0:i0 + 5].agg(",".join, axis=1)
    return seconds, bad, lambda j: (
        f"no clock reading in the YYYY,MM,DD,HH24,MI columns: {fields.iloc[j]!r} (hour 0-23, "
        f"minute 0-59, a calendar date in {YEAR_RANGE[0]}-{YEAR_RANGE[1]})")


def _offset_s(instant_s: np.ndarray, zone: str) -> np.ndarray:
    """UTC offset [s] of ``zone`` at each instant [s since 1970]."""
    ok = ~np.isnan(instant_s)
    out = np.zeros(instant_s.shape)
    if ok.any():
        ns = (instant_s[ok] * 1e9).astype(np.int64)
        wall = local_day_wall_ns(ns, zone)
        out[ok] = (wall - ns) / 1e9
    return out


def _observation_times(clock: dict, station: str | None, day_zone: str | None):
    """(wall clock of the site's zone [s], instant key [int], comparable) of every row."""
    n = next(iter(clock.values()))[0].size
    comparable = np.ones(n, dtype=bool)
    if station is None:  # the day of the file's own clock; the instant of an unmoving one
        wall = clock["local"][0] if "local" in clock else clock.get(
            "standard", clock.get("utc"))[0]
        key = clock["utc"][0] if "utc" in clock else clock.get("standard", (wall,))[0]
        return wall, np.nan_to_num(key, nan=0).astype(np.int64), comparable
    if "utc" in clock:
        instant = clock["utc"][0]
    elif "standard" in clock:
        instant = clock["standard"][0] - _standard_offset(station).total_seconds()
    else:
        local = clock["local"][0]
        ok = ~np.isnan(local)
        naive = (np.nan_to_num(local, nan=0) * 1e9).astype(np.int64)
        _, _, _, twice, _ = naive_days(naive, ok, station, day_zone)
        comparable = ~twice
        if day_zone == station:
            return local, naive // 10**9, comparable
        early = _localize_s(local, station)
        instant = early
    wall = instant + _offset_s(instant, day_zone)
    return wall, np.nan_to_num(instant, nan=0).astype(np.int64), comparable


def _localize_s(local_s: np.ndarray, zone: str) -> np.ndarray:
    """Instants [s] of naive local times in ``zone`` (the earlier of a repeated hour's two)."""
    ok = ~np.isnan(local_s)
    out = np.full(local_s.shape, np.nan)
    if ok.any():
        index = pd.DatetimeIndex((local_s[ok] * 1e9).astype(np.int64).astype("datetime64[ns]"))
        placed = index.tz_localize(zone, ambiguous=np.ones(ok.sum(), dtype=bool),
                                   nonexistent="shift_forward").as_unit("ns").asi8
        out[ok] = placed / 1e9
    return out


def _local_standard_contradiction(clock: dict, station: str | None):
    """Rows whose local and standard times disagree, and the reason (see
    :func:`read_bom_half_hourly`)."""
    if "local" not in clock or "standard" not in clock:
        n = next(iter(clock.values()))[0].size
        return np.zeros(n, dtype=bool), lambda j: ""
    local, standard = clock["local"][0], clock["standard"][0]
    ok = ~np.isnan(local) & ~np.isnan(standard)
    shift_min = np.where(ok, (local - standard) / 60.0, 0.0)
    if station is None:
        bad = ok & ~np.isin(np.round(shift_min, 6), (0.0, 30.0, 60.0))
        return bad, lambda j: (f"local time is {shift_min[j]:+g} min from standard time (a "
                               "daylight saving shift is 0, 30 or 60 min)")
    std_offset = _standard_offset(station).total_seconds()
    instant = standard - std_offset
    expected = np.where(ok, (_offset_s(instant, station) - std_offset) / 60.0, 0.0)
    bad = ok & (np.abs(shift_min - expected) > 1e-6)
    return bad, lambda j: (f"local time is {shift_min[j]:+g} min from standard time, but "
                           f"{expected[j]:+g} min in {station} at that instant")


def _air_temperature_checks(path, header, table, rail_temperature, clock_hour):
    """The air temperature [degC] of each row, which rows have a usable one (not empty, flag
    kept), the dew point [degC] (NaN where absent or flagged), and the checks of the rest (not
    a number; air or rail outside the Magnus form's range), for :func:`read_bom_half_hourly`
    with a rail-temperature assumption."""
    if AWS_AIR_TEMPERATURE not in header:
        raise InputError(path, f"missing column {AWS_AIR_TEMPERATURE!r} (RH at the rail needs "
                         "the air temperature of each observation)", line=1,
                         column=AWS_AIR_TEMPERATURE)
    i_t = header.index(AWS_AIR_TEMPERATURE)
    i_tq = (header.index(AWS_AIR_TEMPERATURE_QUALITY)
            if AWS_AIR_TEMPERATURE_QUALITY in header else None)
    t_text = table.iloc[:, i_t].fillna("")
    t_air = pd.to_numeric(t_text.where(t_text != "", None), errors="coerce").to_numpy(float)
    lo, hi = rail_temperature.valid_range_c
    offset = rail_temperature.rail_minus_air_c(np.nan_to_num(clock_hour))
    with np.errstate(invalid="ignore"):
        bad_number = np.isnan(t_air) & (t_text != "").to_numpy()
        out_of_range = ((t_air < lo) | (t_air > hi)
                        | (t_air + offset < lo) | (t_air + offset > hi))
    t_quality = (table.iloc[:, i_tq].fillna("") if i_tq is not None
                 else pd.Series("", index=table.index))
    usable = ~np.isnan(t_air) & t_quality.isin(AWS_QUALITY_KEPT).to_numpy()
    checks = [
        (bad_number, AWS_AIR_TEMPERATURE,
         lambda j: f"air temperature is not a number: {t_text.iloc[j]!r}"),
        (out_of_range, AWS_AIR_TEMPERATURE,
         lambda j: f"air temperature {t_text.iloc[j]} degC with the rail {offset[j]:+.3g} "
                   f"degC is outside the Magnus form's range {lo:g} to {hi:g} degC"),
    ]
    t_dew = np.full(len(table), np.nan)
    if AWS_DEW_POINT in header:
        d_text = table.iloc[:, header.index(AWS_DEW_POINT)].fillna("")
        t_dew = pd.to_numeric(d_text.where(d_text != "", None),
                              errors="coerce").to_numpy(float)
        checks.append((np.isnan(t_dew) & (d_text != "").to_numpy(), AWS_DEW_POINT,
                       lambda j: f"dew point is not a number: {d_text.iloc[j]!r}"))
        if AWS_DEW_POINT_QUALITY in header:
            d_quality = table.iloc[:, header.index(AWS_DEW_POINT_QUALITY)].fillna("")
            t_dew = np.where(d_quality.isin(AWS_QUALITY_KEPT).to_numpy(), t_dew, np.nan)
    return t_air, usable, t_dew, checks


def _rail_surface_rh(path, rh, keep, t_air, clock_hour, rail_temperature):
    """RH at the rail of each kept observation (:func:`read_bom_half_hourly`); returns
    (rh, keep, rail temperature, notes). Observations with RH 0 carry no vapour to move and
    are unused."""
    keep = keep & (rh > 0.0)
    t_rail = np.full(rh.shape, np.nan)
    t_rail[keep] = rail_temperature.rail_temperature_c(t_air[keep], clock_hour[keep])
    rail = np.full(rh.shape, np.nan)
    rail[keep] = rail_temperature.surface_rh_percent(t_air[keep], rh[keep], t_rail[keep])
    condensing = int(np.sum(rail[keep] >= 100.0))
    notes = (f"RH at the rail surface: {rail_temperature.label()}",
             f"{path.name}: {condensing:,d} of {int(keep.sum()):,d} observations with the rail at "
             "or below the dew point, read as 100 %")
    return np.minimum(rail, 100.0), keep, t_rail, notes


