"""Axle passes: read and validate a passes file, and place each pass on its local day.

*passes* -- CSV or Parquet, one row per axle pass (also in ``data/README.md``):

- ``timestamp``: ISO 8601 with a UTC offset (``2019-03-01T07:15:02.5+10:30``), or naive local
  time when a time zone ``tz`` is given; in Parquet also a timestamp column;
- ``speed_kmh``: axle-pass speed [km/h], a finite number > 0;
- ``squeal``: ``0``/``1``/``true``/``false`` (any case);
- optional ``level_db`` (number or empty), ``axle_id``, ``vehicle_id``, ``direction``; any other
  column is kept and ignored.

A pass belongs to the *local calendar day* of its timestamp in zone ``tz`` (DST-correct, via the
IANA database in ``tzdata``). Without ``tz``, timestamps must carry an offset and a pass belongs to
the date written in its timestamp (its own wall clock); timestamps written in UTC then group by
UTC day, so give ``tz`` for such files. Time stamps and zones are handled here for every reader
(:func:`timestamp_column`, also used by :mod:`squeal.io.weather` for sub-daily weather).

Rows are checked by the engine of :mod:`squeal.io.tables` (strict: the first bad row stops with one
located error; lenient: bad rows are set aside with their reasons).
"""

from __future__ import annotations

import zoneinfo
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from squeal.errors import InputError, SquealError
from squeal.io.tables import (
    EPOCH,
    NS_PER_DAY,
    NS_RANGE,
    UNIT_NS,
    YEAR_RANGE,
    Check,
    ColumnError,
    ColumnTypeError,
    Source,
    apply_checks,
    as_array,
    as_bool,
    null_mask,
    numeric_column,
    open_table,
    text_at,
    trimmed_text,
)

REQUIRED_PASS_COLUMNS = ("timestamp", "speed_kmh", "squeal")
#: Default ceiling of a plausible axle-pass speed [km/h]: above any train on a curve tight
#: enough to squeal (an assumption, documented in data/README.md); faster rows are bad rows.
MAX_SPEED_KMH = 250.0
OPTIONAL_PASS_COLUMNS = ("level_db", "axle_id", "vehicle_id", "direction")
_DATE = r"\d{4}-\d{2}-\d{2}"
_TIME = r"\d{2}:\d{2}(?::\d{2}(?:\.\d{1,9})?)?"
#: ISO 8601 (extended) with a UTC offset in any of its forms: Z, +HH, +HHMM, +HH:MM.
ISO_WITH_OFFSET = rf"^{_DATE}[T ]{_TIME}(?:[Zz]|[+-]\d{{2}}(?::?\d{{2}})?)$"
#: ISO 8601 local (naive) time, or a date alone (midnight).
ISO_NAIVE = rf"^{_DATE}(?:[T ]{_TIME})?$"


def zone_problem(tz: str) -> str | None:
    """Why zone ``tz`` cannot be used, or None: it must be known to zoneinfo (the IANA
    database of ``tzdata``), pandas and pyarrow alike, so no zone name can fail later on."""
    try:
        zoneinfo.ZoneInfo(tz)
    except (zoneinfo.ZoneInfoNotFoundError, ValueError, OSError):
        return "unknown time zone"
    try:
        pc.local_timestamp(pa.array([0], pa.timestamp("s", tz)))
        pd.DatetimeIndex(["2001-01-01"]).tz_localize(tz)
    except (pa.ArrowException, ValueError, KeyError, TypeError):
        return "a time zone name the date libraries (pyarrow, pandas) do not all know"
    return None


def check_time_zone(tz: str | None) -> str | None:
    """Return ``tz`` if it names a usable IANA time zone (or is None), else raise SquealError.

    >>> check_time_zone("Australia/Adelaide")
    'Australia/Adelaide'
    """
    if tz is None:
        return None
    problem = zone_problem(tz)
    if problem is not None:
        hint = (f"; try {tz.split('/', 1)[1]!r}" if tz.startswith(("posix/", "right/"))
                and zone_problem(tz.split("/", 1)[1]) is None else "")
        raise SquealError(f"{problem} {tz!r} (use an IANA name such as "
                          f"Australia/Adelaide{hint})")
    return tz


def _column_zone(column: str, tz: str) -> str:
    """The zone of a Parquet timestamp column, if usable (fixed offsets such as +10:00 too)."""
    try:
        pc.local_timestamp(pa.array([0], pa.timestamp("s", tz)))
        pd.DatetimeIndex(["2001-01-01"]).tz_localize("UTC").tz_convert(tz)
    except (pa.ArrowException, ValueError, KeyError, TypeError):
        raise ColumnError(column, f"timestamp column has an unknown time zone {tz!r}: give the "
                          "site's time zone (--tz ZONE) to read its instants") from None
    return tz


_SQUEAL_WORDS = pa.array(["0", "1", "true", "false"])


def squeal_column(arr: pa.Array) -> tuple[np.ndarray, list[Check]]:
    shown = text_at(arr)
    if pa.types.is_boolean(arr.type):
        missing = null_mask(arr)
        values = as_bool(pc.fill_null(arr, False))
        invalid = np.zeros(len(arr), dtype=bool)
    elif pa.types.is_integer(arr.type) or pa.types.is_floating(arr.type):
        missing = null_mask(arr)
        numbers = np.asarray(pc.fill_null(pc.cast(arr, pa.float64()), 0.0).to_numpy(), float)
        invalid = ~missing & (numbers != 0) & (numbers != 1)
        values = numbers == 1
    elif pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type):
        text, missing = trimmed_text(arr)
        lower = pc.utf8_lower(text)
        invalid = ~missing & ~as_bool(pc.is_in(lower, value_set=_SQUEAL_WORDS))
        values = as_bool(pc.fill_null(pc.is_in(lower, value_set=pa.array(["1", "true"])), False))
    else:
        raise ColumnTypeError("squeal", arr.type, "0/1 or true/false")
    return values, [
        Check("squeal", missing, lambda i: "squeal is missing", shown),
        Check("squeal", invalid,
               lambda i: f"squeal must be 0, 1, true or false, got {shown(i)!r}", shown),
    ]


def local_day_from_instant(instant: np.ndarray, unit_ns: int, tz: str) -> np.ndarray:
    """Local calendar day (days since 1970-01-01) in zone ``tz`` of integer UTC instants.

    ``instant`` counts units of ``unit_ns`` nanoseconds since the epoch. The zone's UTC offset is
    sampled every 15 minutes over the span of the data (every offset change of the IANA database
    since 1970 falls on a quarter hour of UTC), and each instant gets the offset in force at it
    by :func:`numpy.searchsorted` -- much cheaper than converting every timestamp.
    """
    if instant.size == 0:
        return np.zeros(0, dtype=np.int64)
    step = 15 * 60 * 10**9 // unit_ns
    lo = (int(instant.min()) // step - 1) * step
    hi = (int(instant.max()) // step + 2) * step
    per_day = NS_PER_DAY // unit_ns
    if (hi - lo) // step > 2_000_000:  # a span of more than ~57 years: convert each instead
        unit = {v: k for k, v in UNIT_NS.items()}[unit_ns]
        local = pc.local_timestamp(pa.array(instant, pa.timestamp(unit, tz)))
        return np.floor_divide(np.asarray(local.cast(pa.int64()).to_numpy(), np.int64), per_day)
    grid = np.arange(lo, hi + step, step, dtype=np.int64)
    utc = pd.DatetimeIndex((grid * unit_ns).astype("datetime64[ns]")).tz_localize("UTC")
    offset = (utc.tz_convert(tz).tz_localize(None).asi8 - utc.tz_localize(None).asi8) // unit_ns
    change = np.flatnonzero(np.diff(offset)) + 1
    starts = grid[change]
    offsets = np.concatenate([[offset[0]], offset[change]])
    if starts.size == 0:
        return np.floor_divide(instant + offsets[0], per_day)
    which = np.searchsorted(starts, instant, side="right")
    return np.floor_divide(instant + offsets[which], per_day)


def _localize_naive_ns(naive_ns: np.ndarray, ok: np.ndarray, tz: str):
    """Flags of naive local times that are ambiguous or nonexistent in ``tz`` (DST changes)."""
    values = np.where(ok, naive_ns, 0).astype("datetime64[ns]")
    index = pd.DatetimeIndex(values)
    ambiguous_or_gap = np.asarray(
        index.tz_localize(tz, ambiguous="NaT", nonexistent="NaT").isna()) & ok
    gap = np.zeros_like(ambiguous_or_gap)
    if ambiguous_or_gap.any():
        sub = index[ambiguous_or_gap]
        shifted = sub.tz_localize(tz, ambiguous="NaT", nonexistent="shift_forward")
        gap[np.flatnonzero(ambiguous_or_gap)] = np.asarray(~shifted.isna())
    return ambiguous_or_gap & ~gap, gap


def _parse_iso(text: pa.Array, with_offset: bool):
    """int64 ns since epoch (UTC instants, or naive wall clock), a mask of unparseable rows and
    a mask of rows whose year is outside :data:`YEAR_RANGE` (their ns are 0)."""
    n = len(text)
    target = pa.timestamp("ns", "UTC") if with_offset else pa.timestamp("ns")
    try:  # fast path: pyarrow refuses anything it cannot hold in ns
        ns = pc.cast(text, target).cast(pa.int64()).to_numpy(zero_copy_only=False)
        return np.asarray(ns, dtype=np.int64), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        pass
    four_digits = as_bool(pc.fill_null(pc.match_substring_regex(text, r"^\d{4}-"), False))
    year = pc.if_else(pa.array(four_digits), pc.utf8_slice_codeunits(text, 0, 4), "2000")
    year = np.asarray(pc.cast(year, pa.int32()).to_numpy(zero_copy_only=False))
    out_of_range = four_digits & ((year < YEAR_RANGE[0]) | (year > YEAR_RANGE[1]))
    if out_of_range.any():
        text = pc.if_else(pa.array(out_of_range),
                          "2000-01-01T00:00:00" + ("Z" if with_offset else ""), text)
    series = pd.Series(np.asarray(text.to_numpy(zero_copy_only=False), dtype=object))
    parsed = pd.to_datetime(series, format="ISO8601", utc=True, errors="coerce")
    parsed = parsed.dt.tz_localize(None)  # UTC instants; naive text keeps its wall clock
    bad = parsed.isna().to_numpy() | out_of_range
    ns = parsed.fillna(pd.Timestamp(0)).astype("datetime64[ns]").to_numpy().astype(np.int64)
    return np.where(bad, 0, ns), bad & ~out_of_range, out_of_range


def timestamp_column(arr: pa.Array, tz: str | None, column: str = "timestamp",
                     instants: dict | None = None):
    """Local calendar day (int days since 1970-01-01) of each timestamp, and the checks.

    ``instants``, when given, receives under ``"ns"`` an int64 per row that is equal for equal
    times (UTC ns, or wall-clock ns of naive times; garbage on bad rows).
    """
    n = len(arr)
    key = np.zeros(n, dtype=np.int64)
    if instants is not None:
        instants["ns"] = key
    shown = text_at(arr)
    day = np.zeros(n, dtype=np.int64)
    checks: list[Check] = []
    outside = Check(column, np.zeros(n, dtype=bool), lambda i: (
        f"timestamp {shown(i)!r} is outside the years {YEAR_RANGE[0]}-{YEAR_RANGE[1]} "
        "(a clock fault?)"), shown)
    if pa.types.is_timestamp(arr.type):
        missing = null_mask(arr)
        unit_ns = UNIT_NS[arr.type.unit]
        raw = np.asarray(pc.fill_null(arr, 0).cast(pa.int64()).to_numpy(), np.int64)
        outside.bad = ~missing & ((raw < NS_RANGE[0] // unit_ns) | (raw > NS_RANGE[1] // unit_ns))
        unusable = missing | outside.bad
        if unusable.any():  # give them a harmless value; they are reported, never used
            raw = np.where(unusable, raw[~unusable][0] if not unusable.all() else 0, raw)
        checks += [Check(column, missing, lambda i: "timestamp is missing", shown), outside]
        key[:] = raw
        if arr.type.tz is not None:
            zone = tz or _column_zone(column, arr.type.tz)
            return local_day_from_instant(raw, unit_ns, zone), checks
        naive_ns = raw * unit_ns
        if tz is None:
            checks.append(Check(column, ~unusable, lambda i: (
                "timestamps have no time zone: give the site's time zone (--tz ZONE)"), shown))
            return day, checks
        ambiguous, gap = _localize_naive_ns(naive_ns, ~unusable, tz)
        day = np.floor_divide(naive_ns, NS_PER_DAY)
        return day, checks + _dst_checks(column, ambiguous, gap, tz, shown)
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        raise ColumnTypeError(column, arr.type, "ISO 8601 text or a timestamp column")

    text, missing = trimmed_text(arr)
    has_offset = as_bool(pc.fill_null(pc.match_substring_regex(text, ISO_WITH_OFFSET), False))
    has_offset &= ~missing
    naive = ~missing & ~has_offset
    if naive.any():  # anything neither form is refused, never guessed at
        naive_form = as_bool(pc.fill_null(pc.match_substring_regex(text, ISO_NAIVE), False))
        unparseable = naive & ~naive_form
        naive &= naive_form
    else:
        unparseable = np.zeros(n, dtype=bool)
    ambiguous = np.zeros(n, dtype=bool)
    gap = np.zeros(n, dtype=bool)
    no_zone = np.zeros(n, dtype=bool)
    if has_offset.any():
        rows = np.flatnonzero(has_offset) if not has_offset.all() else None
        sub = text if rows is None else text.take(pa.array(rows))
        utc_ns, bad, far = _parse_iso(sub, with_offset=True)
        if rows is None:
            key[:] = utc_ns
        else:
            key[rows] = utc_ns
        if tz is not None:
            local = pc.local_timestamp(pa.array(utc_ns, pa.timestamp("ns", tz)))
            sub_day = np.floor_divide(np.asarray(local.cast(pa.int64()).to_numpy(), np.int64),
                                      NS_PER_DAY)
        else:  # the calendar date as written, in the timestamp's own offset
            written = pc.utf8_slice_codeunits(sub, 0, 10)
            try:
                sub_day = np.asarray(pc.cast(written, pa.date32()).cast(pa.int32()).to_numpy(
                    zero_copy_only=False), dtype=np.int64)
            except pa.ArrowInvalid:
                dates = pd.to_datetime(pd.Series(np.asarray(written.to_numpy(
                    zero_copy_only=False), dtype=object)), format="%Y-%m-%d", errors="coerce")
                bad = bad | dates.isna().to_numpy()
                sub_day = np.floor_divide(dates.fillna(pd.Timestamp(0)).astype(
                    "datetime64[ns]").to_numpy().astype(np.int64), NS_PER_DAY)
        if rows is None:
            day, unparseable, outside.bad = sub_day, bad, far
        else:
            day[rows], outside.bad[rows] = sub_day, far
            unparseable[rows] |= bad
    if naive.any():
        rows = np.flatnonzero(naive)
        naive_ns, bad, far = _parse_iso(text.take(pa.array(rows)), with_offset=False)
        key[rows] = naive_ns
        unparseable[rows] |= bad
        outside.bad[rows] = far
        if tz is None:
            no_zone[rows] = ~bad & ~far
        else:
            amb, gp = _localize_naive_ns(naive_ns, ~bad & ~far, tz)
            day[rows] = np.floor_divide(naive_ns, NS_PER_DAY)
            ambiguous[rows], gap[rows] = amb, gp
    checks += [
        Check(column, missing, lambda i: "timestamp is missing", shown),
        Check(column, unparseable, lambda i: (
            f"cannot parse timestamp {shown(i)!r} (expected ISO 8601, "
            "e.g. 2019-03-01T07:15:00+10:30)"), shown),
        outside,
        Check(column, no_zone, lambda i: (
            f"timestamp {shown(i)!r} has no UTC offset: add one, or give the site's time zone "
            "(--tz ZONE)"), shown),
    ]
    return day, checks + _dst_checks(column, ambiguous, gap, tz, shown)


def _dst_checks(column: str, ambiguous, gap, tz: str | None, shown) -> list[Check]:
    """Checks of naive local times that happen twice (clocks go back) or never (they go
    forward) in zone ``tz``."""
    return [
        Check(column, ambiguous, lambda i: (
            f"ambiguous local time {shown(i)!r} in {tz} (clocks go back: it happens twice)"),
            shown),
        Check(column, gap, lambda i: (
            f"local time {shown(i)!r} does not exist in {tz} (clocks go forward)"), shown),
    ]


@dataclass
class PassArrays:
    """Validated passes as arrays (the fast path behind :func:`load_days`).

    Attributes
    ----------
    day : numpy.ndarray of int64
        Local calendar day of each good pass, as days since 1970-01-01.
    speed_kmh : numpy.ndarray of float
        Speed of each good pass [km/h].
    squeal : numpy.ndarray of bool
        Whether each good pass squealed.
    good : numpy.ndarray of bool
        Which rows of the file (in order) are good.
    n_read : int
        Rows read (good + rejected; for CSV including rows with the wrong field count).
    rejects : list of tuple
        ``(file, line, column, reason, value)`` of each rejected row (lenient mode).
    source : Source
        The table as read.
    n_duplicate : int
        Rejected rows that repeat an earlier row in every field (lenient mode).
    """

    day: np.ndarray
    speed_kmh: np.ndarray
    squeal: np.ndarray
    good: np.ndarray
    n_read: int
    rejects: list
    source: Source
    n_duplicate: int = 0


def validated_passes(passes_path, tz: str | None = None, lenient: bool = False,
                     check_optional: bool = False,
                     max_speed_kmh: float = MAX_SPEED_KMH) -> PassArrays:
    """Read and validate a passes file; return the good passes as arrays (see module doc).

    The required columns are always checked; ``level_db`` (the one optional column with a
    type) only when ``check_optional`` -- :func:`load_days` does not use it and skips it.
    A speed above ``max_speed_kmh`` [km/h] makes a bad row; a row equal in every field to an
    earlier one too (reason :data:`DUPLICATE_REASON`).
    """
    tz = check_time_zone(tz)
    wanted = (*REQUIRED_PASS_COLUMNS, "level_db") if check_optional else REQUIRED_PASS_COLUMNS
    source = open_table(passes_path, REQUIRED_PASS_COLUMNS, "passes", lenient,
                         parquet_columns=wanted)
    table = source.table
    instants: dict = {}
    try:
        day, checks = timestamp_column(as_array(table["timestamp"]), tz, instants=instants)
        speed, speed_checks = numeric_column(as_array(table["speed_kmh"]), "speed_kmh",
                                             positive=True, allow_missing=False,
                                             maximum=max_speed_kmh,
                                             maximum_option="--max-speed-kmh")
        squeal, squeal_checks = squeal_column(as_array(table["squeal"]))
        checks += speed_checks + squeal_checks
        if check_optional and "level_db" in table.column_names:
            _, level_checks = numeric_column(as_array(table["level_db"]), "level_db",
                                              positive=False, allow_missing=True)
            checks += level_checks
    except ColumnError as err:
        raise InputError(source.path, err.message, column=err.column) from None
    duplicate = duplicate_rows(source, instants["ns"], speed, squeal)
    checks.append(duplicate)
    good = apply_checks(source, checks, lenient)
    n_read = table.num_rows + len(source.skipped_lines)
    if not good.all():
        day, speed, squeal = day[good], speed[good], squeal[good]
    n_duplicate = sum(1 for r in source.rejects if str(r[3]).startswith(DUPLICATE_REASON))
    return PassArrays(day=day, speed_kmh=speed, squeal=squeal, good=good,
                      n_read=n_read, rejects=source.rejects, source=source,
                      n_duplicate=n_duplicate)


def duplicate_rows(source: Source, instant_ns: np.ndarray, speed: np.ndarray,
                    squeal: np.ndarray) -> Check:
    """Rows equal in every field to an earlier row (a logger writing a pass twice).

    Only rows with the same time, speed and squeal can be equal, so those few are compared in
    every column of the file; a file in time order costs two passes over the times, any other
    a sort.
    """
    n = len(instant_ns)
    bad = np.zeros(n, dtype=bool)
    first_of = np.zeros(n, dtype=np.int64)
    if n < 2 or np.all(instant_ns[1:] > instant_ns[:-1]):
        return _duplicate_check(source, bad, first_of)
    if np.all(instant_ns[1:] >= instant_ns[:-1]):  # in time order: equal times are adjacent
        order = np.arange(n)
    else:
        order = np.argsort(instant_ns)
    sorted_ns = instant_ns[order]
    same_as_next = sorted_ns[1:] == sorted_ns[:-1]
    in_group = np.zeros(n, dtype=bool)
    in_group[:-1] |= same_as_next
    in_group[1:] |= same_as_next
    rows = np.sort(order[in_group])
    if rows.size == 0:
        return _duplicate_check(source, bad, first_of)
    few = pd.DataFrame({"t": instant_ns[rows], "v": speed[rows], "s": squeal[rows]})
    rows = rows[few.duplicated(keep=False).to_numpy()]
    if rows.size == 0:
        return _duplicate_check(source, bad, first_of)
    table = source.table
    if len(table.column_names) < len(source.columns):  # compare every column of the file
        table = open_table(source.path, (), "passes", lenient=True).table
    frame = table.take(pa.array(rows)).to_pandas().astype(str)
    repeated = frame.duplicated(keep="first").to_numpy()
    key = frame.apply(tuple, axis=1)
    first_row = {}
    for row, k, rep in zip(rows.tolist(), key.tolist(), repeated.tolist(), strict=True):
        if not rep:
            first_row.setdefault(k, row)
        else:
            bad[row] = True
            first_of[row] = first_row[k]
    return _duplicate_check(source, bad, first_of)


#: The reason given for a pass row that repeats an earlier one.
DUPLICATE_REASON = "duplicate row"


def _duplicate_check(source: Source, bad: np.ndarray, first_of: np.ndarray) -> Check:
    def reason(i: int) -> str:
        where = int(source.locations(np.array([first_of[i]]))[0])
        unit = "row" if source.kind == "parquet" else "line"
        return f"{DUPLICATE_REASON}: every field equals {unit} {where}"

    return Check(None, bad, reason, lambda i: "")


def read_passes(passes_path, tz: str | None = None, lenient: bool = False,
                max_speed_kmh: float = MAX_SPEED_KMH) -> pd.DataFrame:
    """The good passes of a file as a DataFrame: every column of the file, parsed.

    Columns: ``timestamp`` (as in the file: text for CSV), ``local_date`` (datetime64[ns], the
    local calendar day), ``speed_kmh`` (float), ``squeal`` (bool), and every other column of the
    file (optional and extra columns are kept; CSV columns as text).
    """
    arrays = validated_passes(passes_path, tz, lenient, check_optional=True,
                              max_speed_kmh=max_speed_kmh)
    source = arrays.source
    table = source.table
    if len(source.columns) > len(table.column_names):  # read the columns not checked
        table = open_table(source.path, REQUIRED_PASS_COLUMNS, "passes", lenient=True).table
    frame = table.filter(pa.array(arrays.good)).to_pandas()
    frame["speed_kmh"] = arrays.speed_kmh
    frame["squeal"] = arrays.squeal
    frame.insert(1, "local_date", (EPOCH + arrays.day).astype("datetime64[ns]"))
    return frame
