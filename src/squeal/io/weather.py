"""Weather: daily mean relative humidity per local calendar day, from every weather format.

*weather* -- one of (detected from the file's content by :func:`detect_weather_format`; also in
``data/README.md``):

- daily: ``date`` (``YYYY-MM-DD``, a local calendar day) and ``rh_percent`` [%];
- sub-daily: ``timestamp`` (as for passes, :mod:`squeal.io.passes`) and ``rh_percent``, averaged
  per local day;
- the two file layouts in which the Australian Bureau of Meteorology (BoM) most often hands out
  humidity:

  * :func:`read_bom_daily_observations` -- the "Daily Weather Observations" monthly CSV
    (product IDCJDW...): a few quoted preamble lines, then a header row beginning
    ``,"Date",...`` with the columns ``9am relative humidity (%)`` and
    ``3pm relative humidity (%)``; cp1252 encoded (the degree signs of the temperature columns).
    The day's mean is taken as the average of the 9 am and 3 pm readings, the only two the
    product holds. That average is *not* the 24-hour mean: RH peaks near dawn and bottoms out in
    mid-afternoon, so the 9am/3pm average sits somewhat below the true daily mean in a typical
    diurnal cycle. A day missing either reading has no daily mean.
  * :func:`read_bom_half_hourly` -- the half-hourly automatic-weather-station files
    (``HM01X_Data_<station>_....txt``): one header row whose date-time column names contain
    commas of their own (``Year Month Day Hour Minutes in YYYY,MM,DD,HH24,MI format in Local
    time``), data rows starting ``hm,`` and ending ``#``, values padded with spaces, the column
    ``Relative humidity in percentage %`` followed by ``Quality of relative humidity``.
    Observations flagged W (wrong), S (suspect) or I (inconsistent) are dropped; Y, N, X and
    blank flags are kept. The day's mean is the mean of the kept observations of that local day.

  Both BoM readers read values up to :data:`BOM_RH_TOLERANCE_PERCENT` above 100 % as 100 % and
  reject larger ones. That tolerance is an assumption (humidity sensors near saturation can read
  slightly above 100 %); we could not check what the Bureau's own notes say about such values.

:func:`read_weather` reads one or more files of any of these formats. With ``lenient=True`` a
malformed row is set aside in ``rejects`` instead of stopping (the engine of
:mod:`squeal.io.tables`). The synthetic humidity climate of the stand-in campaign lives in
:mod:`squeal.studies.synthetic`.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from squeal.errors import InputError, SquealError
from squeal.io.passes import check_time_zone, timestamp_column
from squeal.io.tables import (
    EPOCH,
    NS_PER_DAY,
    NS_RANGE,
    YEAR_RANGE,
    Check,
    ColumnError,
    ColumnTypeError,
    Source,
    apply_checks,
    as_array,
    check_daily_duplicates,
    empty_rejects,
    header_fields,
    is_parquet,
    null_mask,
    numeric_column,
    open_table,
    rejects_table,
    sniff,
    text_at,
    trimmed_text,
)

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
#: Readings up to this much above 100 % are read as 100 % (an assumption: sensor tolerance near
#: saturation); larger is an error.
BOM_RH_TOLERANCE_PERCENT = 2.0

_DATE_LIKE = re.compile(r"^\d{4}-\d{1,2}-\d{1,2}$")


@dataclass
class DailyHumidity:
    """Daily mean relative humidity read from one weather file.

    Attributes
    ----------
    days : pandas.DataFrame
        Columns ``date`` (datetime64[ns], local calendar day) and ``rh_percent`` (float, [%]),
        one row per day that has a mean; days without one are absent.
    source_format : str
        ``"daily"``, ``"sub-daily"``, ``"bom-daily-observations"`` or ``"bom-half-hourly"``.
    n_rows_read : int
        Data rows read from the file.
    n_rows_unused : int
        Rows read but not used: empty readings and (BoM AWS) rows with a W/S/I quality flag.
    rejects : pandas.DataFrame
        Rows rejected in lenient mode: ``file``, ``line``, ``column``, ``reason``, ``value``.
    observations : pandas.DataFrame or None
        BoM half-hourly files read for the RH at the rail only: the observations the daily
        means are made of, one row each -- ``time`` (the local clock time of the file's
        date-time columns, naive), ``air_temperature_c``, ``dew_point_c`` (NaN where the file
        has none or flags it W/S/I), ``air_rh_percent`` (the file's RH), ``rail_temperature_c``
        and ``rh_percent`` (the RH at the rail, capped at 100 %). None otherwise.
    notes : tuple of str
        Lines for the account (RH at the rail: the assumption and how many observations had
        the rail at or below the dew point).
    """

    days: pd.DataFrame
    source_format: str
    n_rows_read: int = 0
    n_rows_unused: int = 0
    rejects: pd.DataFrame = field(default_factory=lambda: empty_rejects())
    observations: pd.DataFrame | None = None
    notes: tuple[str, ...] = ()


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
    rh9, checks9 = _rh_readings(field_of(4), DWO_RH_9AM, shown)
    rh3, checks3 = _rh_readings(field_of(5), DWO_RH_3PM, shown)
    good = apply_checks(source, checks + checks9 + checks3, lenient)
    usable = good & ~np.isnan(rh9) & ~np.isnan(rh3)
    days = pd.DataFrame({"date": dates[usable].to_numpy().astype("datetime64[ns]"),
                         "rh_percent": 0.5 * (rh9[usable] + rh3[usable]),
                         "line": source.locations(np.flatnonzero(usable))})
    days = check_daily_duplicates(path, days, lenient, source.rejects).drop(columns="line")
    return DailyHumidity(days=days, source_format="bom-daily-observations",
                         n_rows_read=len(data), n_rows_unused=int((good & ~usable).sum()),
                         rejects=rejects_table(source.rejects))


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
    """BoM RH readings [%] of one column: NaN when empty, 100 when just above 100 (see
    :data:`BOM_RH_TOLERANCE_PERCENT`), and the checks of the rest."""
    values = pd.to_numeric(text.where(text != "", None), errors="coerce").to_numpy(float)
    not_number = np.isnan(values) & (text != "").to_numpy()
    with np.errstate(invalid="ignore"):
        out_of_range = ~np.isfinite(values) & ~np.isnan(values) | (values < 0) | (
            values > 100 + BOM_RH_TOLERANCE_PERCENT)
    return np.minimum(values, 100.0), [
        Check(column, not_number, lambda i: f"relative humidity is not a number: {text[i]!r}",
              lambda i: shown[i]),
        Check(column, out_of_range, lambda i: (
            f"relative humidity must be within 0-100 %, got {text[i]}"), lambda i: shown[i]),
    ]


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
                         rail_temperature=None) -> DailyHumidity:
    """Daily mean RH [%] from a BoM half-hourly AWS file, averaging each local calendar day.

    The day of an observation is the date of its ``... in Local time`` columns (the station's
    clock, daylight saving included). Files that carry only ``Local standard time`` columns are
    converted to zone ``tz`` when it is given (standard time = UTC + the zone's standard offset);
    without ``tz`` their standard-time date is used.

    Parameters
    ----------
    path : str or Path
        The data file.
    tz : str, optional
        IANA time zone of the site, e.g. ``"Australia/Adelaide"``.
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
    if "local" in groups:
        key, i0 = "local", groups["local"]
    elif "standard" in groups:
        key, i0 = "standard", groups["standard"]
    else:
        key, i0 = "utc", groups["utc"]
    if key == "utc" and tz is None:
        raise InputError(path, "only UTC times in this file: give the site's time zone")
    parts = table.iloc[:, i0:i0 + 5].apply(pd.to_numeric, errors="coerce")
    parts.columns = ["year", "month", "day", "hour", "minute"]
    when = pd.to_datetime(parts, errors="coerce")
    if key == "standard" and tz is not None:
        when = (when - _standard_offset(tz)).dt.tz_localize("UTC").dt.tz_convert(tz)
        when = when.dt.tz_localize(None)
    elif key == "utc":
        when = when.dt.tz_localize("UTC").dt.tz_convert(tz).dt.tz_localize(None)
    quality = (table.iloc[:, i_q].fillna("") if i_q is not None  # no flag column: no flags
               else pd.Series("", index=table.index))
    rh_text = table.iloc[:, i_rh].fillna("")
    rh = pd.to_numeric(rh_text.where(rh_text != "", None), errors="coerce").to_numpy(float)
    with np.errstate(invalid="ignore"):
        out_of_range = (rh < 0) | (rh > 100 + BOM_RH_TOLERANCE_PERCENT)
    checks = [  # (rows, column, reason of row j), first failing check of a row wins
        (wrong_width, None, lambda j: f"expected {len(header)} fields, got {len(records[j])}"),
        (when.isna().to_numpy(), header[i0],
         lambda j: "unparseable date-time in the YYYY,MM,DD,HH24,MI columns"),
        (np.isnan(rh) & (rh_text != "").to_numpy(), AWS_RH,
         lambda j: f"relative humidity is not a number: {rh_text.iloc[j]!r}"),
        (out_of_range, AWS_RH,
         lambda j: f"relative humidity must be within 0-100 %, got {rh_text.iloc[j]}"),
    ]
    if rail_temperature is not None:
        clock_hour = (when.dt.hour + when.dt.minute / 60.0).to_numpy(float)
        t_air, t_usable, t_dew, t_checks = _air_temperature_checks(path, header, table,
                                                                   rail_temperature,
                                                                   clock_hour)
        checks += t_checks
    rejected = ~apply_checks(source, [Check(column, bad, reason, lambda j: shown[j])
                                      for bad, column, reason in checks], lenient)
    keep = ~rejected & ~np.isnan(rh) & quality.isin(AWS_QUALITY_KEPT).to_numpy()
    rh = np.minimum(rh, 100.0)
    source_format = "bom-half-hourly"
    observations, notes = None, ()
    if rail_temperature is not None:
        air_rh = rh
        source_format += ", RH at the rail surface"
        rh, keep, t_rail, notes = _rail_surface_rh(path, rh, keep & t_usable, t_air,
                                                   clock_hour, rail_temperature)
        observations = pd.DataFrame({
            "time": when[keep].to_numpy().astype("datetime64[ns]"),
            "air_temperature_c": t_air[keep], "dew_point_c": t_dew[keep],
            "air_rh_percent": air_rh[keep], "rail_temperature_c": t_rail[keep],
            "rh_percent": rh[keep]})
    frame = pd.DataFrame({"date": when.dt.normalize()[keep].to_numpy(), "rh": rh[keep]})
    days = (frame.groupby("date", sort=True)["rh"].mean().rename("rh_percent").reset_index())
    days["date"] = days["date"].astype("datetime64[ns]")
    return DailyHumidity(days=days, source_format=source_format,
                         n_rows_read=len(table), n_rows_unused=int((~keep & ~rejected).sum()),
                         rejects=rejects_table(source.rejects), observations=observations,
                         notes=notes)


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


# --------------------------------------------------------------------------------------------
# Generic daily and sub-daily weather, and every format together
# --------------------------------------------------------------------------------------------

def _read_generic_weather(path: Path, tz: str | None, lenient: bool) -> DailyHumidity:
    head = sniff(path, "weather")
    if is_parquet(head):
        try:
            names = list(pq.read_schema(path).names)
        except (pa.ArrowException, OSError) as err:
            raise InputError(path, f"cannot read Parquet file: {err}") from None
    else:
        names = header_fields(path, head)
    if "rh_percent" not in names:
        raise InputError(path, "missing column 'rh_percent' (weather needs date + rh_percent, "
                         "timestamp + rh_percent, or a BoM file)", line=1, column="rh_percent")
    daily = "date" in names
    if not daily and "timestamp" not in names:
        raise InputError(path, "missing column 'date' (or 'timestamp' for sub-daily weather)",
                         line=1, column="date")
    time_column = "date" if daily else "timestamp"
    source = open_table(path, (time_column, "rh_percent"), "weather", lenient,
                         parquet_columns=(time_column, "rh_percent"))
    table = source.table
    rh_arr = as_array(table["rh_percent"])
    try:
        rh, checks = numeric_column(rh_arr, "rh_percent", positive=False, allow_missing=True)
        shown = text_at(rh_arr)
        with np.errstate(invalid="ignore"):
            checks.append(Check("rh_percent", (rh < 0) | (rh > 100), lambda i: (
                f"relative humidity must be within 0-100 %, got {shown(i)}"), shown))
        if daily:
            day, date_checks = date_column(as_array(table["date"]))
        else:
            day, date_checks = timestamp_column(as_array(table["timestamp"]), tz)
    except ColumnError as err:
        raise InputError(path, err.message, column=err.column) from None
    good = apply_checks(source, date_checks + checks, lenient)
    usable = good & ~np.isnan(rh)
    rows = np.flatnonzero(usable)
    frame = pd.DataFrame({"date": (EPOCH + day[rows]).astype("datetime64[ns]"),
                          "rh_percent": rh[rows]})
    if daily:
        frame["line"] = source.locations(rows) if rows.size else np.zeros(0, np.int64)
        frame = check_daily_duplicates(path, frame, lenient, source.rejects)
        frame = frame.drop(columns="line")
    else:
        frame = frame.groupby("date", sort=True)["rh_percent"].mean().reset_index()
    frame = frame.sort_values("date").reset_index(drop=True)
    rejects = pd.DataFrame(source.rejects, columns=empty_rejects().columns)
    return DailyHumidity(days=frame, source_format="daily" if daily else "sub-daily",
                             n_rows_read=table.num_rows + len(source.skipped_lines),
                             n_rows_unused=int((good & np.isnan(rh)).sum()), rejects=rejects)


def date_column(arr: pa.Array):
    """Calendar day (int days since 1970-01-01) of each ``date`` cell, and the checks."""
    shown = text_at(arr)
    n = len(arr)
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
        raise ColumnTypeError("date", arr.type, "YYYY-MM-DD text or a date column")
    first, last = (int(v) // NS_PER_DAY for v in NS_RANGE)
    outside = ~missing & ~bad & ((days < first) | (days > last))
    days = np.where(outside, 0, days)
    return days, [
        Check("date", missing, lambda i: "date is missing", shown),
        Check("date", bad & ~missing,
               lambda i: f"not a calendar date YYYY-MM-DD: {shown(i)!r}", shown),
        Check("date", outside, lambda i: (
            f"date {shown(i)} is outside the years {YEAR_RANGE[0]}-{YEAR_RANGE[1]}"), shown),
    ]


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
                 lenient: bool = False, rail_temperature=None) -> DailyHumidity:
    """Daily mean relative humidity per local calendar day from one or more weather files.

    ``weather_path`` is a path or a sequence of paths (e.g. one BoM monthly file each); their
    formats are detected one by one. A date given by two files with different values is a
    conflict, like a date repeated within one file. With ``rail_temperature``
    (a :class:`squeal.physics.railtemperature.RailTemperatureAssumption`) every file must be a BoM
    half-hourly file and the RH is that at the rail surface (:func:`read_bom_half_hourly`).

    Returns
    -------
    squeal.io.weather.DailyHumidity
        ``days`` with columns ``date`` and ``rh_percent``.
    """
    tz = check_time_zone(tz)
    paths = [weather_path] if isinstance(weather_path, (str, Path)) else list(weather_path)
    if not paths:
        raise SquealError("no weather file given")
    parts = []
    for p in paths:
        p = Path(p)
        kind = detect_weather_format(p)
        rail_mode = rail_temperature is not None
        if rail_mode and kind != "bom-half-hourly":
            raise InputError(p, f"RH at the rail needs BoM half-hourly files (air temperature "
                             f"with each observation); this is {kind} weather")
        if kind == "bom-daily-observations":
            part = read_bom_daily_observations(p, lenient)
        elif kind == "bom-half-hourly":
            part = read_bom_half_hourly(p, tz, lenient, rail_temperature=rail_temperature)
        else:
            part = _read_generic_weather(p, tz, lenient)
        parts.append((p, part))
    if len(parts) == 1:
        return parts[0][1]
    frames = []
    for p, part in parts:
        frame = part.days.copy()
        frame["line"] = np.nan  # a daily value's line is its file's business, checked there
        frame["file"] = str(p)
        frames.append(frame)
    rejects = [tuple(r) for _, part in parts for r in part.rejects.itertuples(index=False)]
    days = check_daily_duplicates(None, pd.concat(frames, ignore_index=True), lenient, rejects)
    days = days.sort_values("date")[["date", "rh_percent"]].reset_index(drop=True)
    formats = sorted({pt.source_format for _, pt in parts})
    observed = [pt.observations for _, pt in parts if pt.observations is not None]
    return DailyHumidity(
        days=days, source_format="+".join(formats),
        n_rows_read=sum(pt.n_rows_read for _, pt in parts),
        n_rows_unused=sum(pt.n_rows_unused for _, pt in parts),
        rejects=pd.DataFrame(rejects, columns=empty_rejects().columns),
        observations=(pd.concat(observed, ignore_index=True).sort_values("time", kind="stable")
                      .reset_index(drop=True) if observed else None),
        notes=tuple(dict.fromkeys(n for _, pt in parts for n in pt.notes)),
    )
