"""Time stamps and zones for every reader: parse, range-check and place each on its local day.

One routine for every time stamp a user's file holds (:func:`timestamp_column`: passes,
sub-daily weather, a network's files):

- ISO 8601 text with a UTC offset (``2019-03-01T07:15:02.5+10:30``), naive ISO 8601 local time,
  text in a vendor's own layout read with a strptime format (``%d/%m/%Y %H:%M:%S``, ``%f`` for
  fractions of a second), or a Parquet timestamp column;
- a zone is an IANA name (``Australia/Sydney``, from the ``tzdata`` package) or a fixed UTC
  offset (``+10:00``, ``+1000``, ``-03:30``): a logger or a weather station that keeps standard
  time all year is a fixed offset;
- two zones may differ: the zone the naive times are *written* in (``text_tz``: a logger's
  clock, a station's standard time) and the zone whose calendar defines the *days* (``tz``: the
  site's). Without ``text_tz`` the text is in ``tz``.

The one range check: a time stamp or date whose year is outside :data:`YEAR_RANGE` (what 64-bit
nanoseconds since 1970 hold, and what every engine represents) is a bad row naming its value,
never wrapped round.

Daylight saving: a naive local time in the hour the clocks go back happens twice. When both of
its instants fall on the same local date (always, when the days are counted in the zone the
time is written in) the pass is counted on that date and counted in ``info["n_resolved"]``;
only where the two dates differ is the row a bad row ("ambiguous local time"). A local time the
clocks skip (they go forward) is a bad row.
"""

from __future__ import annotations

import re
import zoneinfo

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from squeal.io.tables import (
    NS_PER_DAY,
    NS_RANGE,
    UNIT_NS,
    YEAR_RANGE,
    Check,
    ColumnError,
    ColumnTypeError,
    as_bool,
    null_mask,
    text_at,
    trimmed_text,
)

_DATE = r"\d{4}-\d{2}-\d{2}"
_TIME = r"\d{2}:\d{2}(?::\d{2}(?:\.\d{1,9})?)?"
#: ISO 8601 (extended) with a UTC offset in any of its forms: Z, +HH, +HHMM, +HH:MM.
ISO_WITH_OFFSET = rf"^{_DATE}[T ]{_TIME}(?:[Zz]|[+-]\d{{2}}(?::?\d{{2}})?)$"
#: ISO 8601 local (naive) time, or a date alone (midnight).
ISO_NAIVE = rf"^{_DATE}(?:[T ]{_TIME})?$"
#: A fixed UTC offset as a zone: ``+10:00``, ``+1000``, ``-03:30`` (also after ``UTC``).
FIXED_OFFSET = re.compile(r"^(?:UTC)?([+-])(\d{2}):?(\d{2})$")
#: Zone names whose meaning depends on the machine (its /etc/localtime), refused.
MACHINE_ZONES = frozenset({"localtime", "posixrules", "Factory"})


def fixed_offset(tz: str) -> str | None:
    """``tz`` as ``+HH:MM`` when it is a fixed UTC offset within +-14:00, else None.

    >>> fixed_offset("+1000"), fixed_offset("UTC-03:30"), fixed_offset("Australia/Perth")
    ('+10:00', '-03:30', None)
    """
    m = FIXED_OFFSET.match(tz.strip()) if isinstance(tz, str) else None
    if m is None:
        return None
    sign, hours, minutes = m.groups()
    if int(minutes) >= 60 or int(hours) * 60 + int(minutes) > 14 * 60:
        return None
    return f"{sign}{hours}:{minutes}"


def zone_problem(tz: str) -> str | None:
    """Why zone ``tz`` cannot be used, or None: a fixed offset (:data:`FIXED_OFFSET`), or an
    IANA name known to zoneinfo (the ``tzdata`` database), pandas and pyarrow alike, so no
    zone name can fail later on; never one that means the machine's own zone."""
    if fixed_offset(tz) is not None:
        return None
    if FIXED_OFFSET.match(str(tz).strip()):
        return "a UTC offset beyond +-14:00"
    if tz in MACHINE_ZONES:
        return "a zone that depends on the machine"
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
    """``tz`` if it names a usable zone (or is None; a fixed offset as ``+HH:MM``), else raise
    :class:`~squeal.errors.SquealError`.

    >>> check_time_zone("Australia/Adelaide"), check_time_zone("+1000")
    ('Australia/Adelaide', '+10:00')
    """
    from squeal.errors import SquealError

    if tz is None:
        return None
    problem = zone_problem(tz)
    if problem is not None:
        hint = (f"; try {tz.split('/', 1)[1]!r}" if tz.startswith(("posix/", "right/"))
                and zone_problem(tz.split("/", 1)[1]) is None else "")
        raise SquealError(f"{problem} {tz!r} (use an IANA name such as "
                          f"Australia/Adelaide, or a fixed offset such as +10:00{hint})")
    return fixed_offset(tz) or tz


def _column_zone(column: str, tz: str) -> str:
    """The zone of a Parquet timestamp column, if usable (fixed offsets such as +10:00 too)."""
    try:
        pc.local_timestamp(pa.array([0], pa.timestamp("s", tz)))
        pd.DatetimeIndex(["2001-01-01"]).tz_localize("UTC").tz_convert(tz)
    except (pa.ArrowException, ValueError, KeyError, TypeError):
        raise ColumnError(column, f"timestamp column has an unknown time zone {tz!r}: give the "
                          "site's time zone (--tz ZONE) to read its instants") from None
    return tz


def local_wall_clock(instant: np.ndarray, unit_ns: int, tz: str) -> np.ndarray:
    """Local wall-clock time in zone ``tz`` of integer UTC instants, in the same units
    (``unit_ns`` nanoseconds since the epoch).

    The zone's UTC offset is sampled every 15 minutes over the span of the data (every offset
    change of the IANA database since 1970 falls on a quarter hour of UTC), and each instant
    gets the offset in force at it by :func:`numpy.searchsorted` -- much cheaper than
    converting every timestamp.
    """
    if instant.size == 0:
        return np.zeros(0, dtype=np.int64)
    step = 15 * 60 * 10**9 // unit_ns
    lo = (int(instant.min()) // step - 1) * step
    hi = (int(instant.max()) // step + 2) * step
    if (hi - lo) // step > 2_000_000:  # a span of more than ~57 years: convert each instead
        unit = {v: k for k, v in UNIT_NS.items()}[unit_ns]
        local = pc.local_timestamp(pa.array(instant, pa.timestamp(unit, tz)))
        return np.asarray(local.cast(pa.int64()).to_numpy(), np.int64)
    grid = np.arange(lo, hi + step, step, dtype=np.int64)
    utc = pd.DatetimeIndex((grid * unit_ns).astype("datetime64[ns]")).tz_localize("UTC")
    offset = (utc.tz_convert(tz).tz_localize(None).asi8 - utc.tz_localize(None).asi8) // unit_ns
    change = np.flatnonzero(np.diff(offset)) + 1
    starts = grid[change]
    offsets = np.concatenate([[offset[0]], offset[change]])
    if starts.size == 0:
        return instant + offsets[0]
    return instant + offsets[np.searchsorted(starts, instant, side="right")]


def local_day_wall_ns(instant_ns: np.ndarray, tz: str) -> np.ndarray:
    """:func:`local_wall_clock` of UTC instants in ns."""
    return local_wall_clock(np.asarray(instant_ns, np.int64), 1, tz)


def local_day_from_instant(instant: np.ndarray, unit_ns: int, tz: str) -> np.ndarray:
    """Local calendar day (days since 1970-01-01) in zone ``tz`` of integer UTC instants
    (units of ``unit_ns`` nanoseconds since the epoch; :func:`local_wall_clock`)."""
    return np.floor_divide(local_wall_clock(instant, unit_ns, tz), NS_PER_DAY // unit_ns)


def _localize(naive_ns: np.ndarray, tz: str, ambiguous) -> np.ndarray:
    """UTC ns of naive local times in ``tz`` (NaT, as int64 min, where none or ambiguous)."""
    index = pd.DatetimeIndex(naive_ns.astype("datetime64[ns]"))
    return np.asarray(index.tz_localize(tz, ambiguous=ambiguous, nonexistent="NaT")
                      .as_unit("ns").asi8, np.int64)


_NAT = np.iinfo(np.int64).min


def naive_days(naive_ns: np.ndarray, ok: np.ndarray, text_tz: str, day_tz: str | None):
    """Local day of naive local times written in ``text_tz``, counted in ``day_tz``.

    Returns ``(day, ambiguous, gap, resolved, wall)``: the masks of times that happen twice
    with their instants on two different local dates, of times that never happen (clocks go
    forward), and of times that happen twice on one local date (counted on it); and the wall
    clock [ns] of each in ``day_tz``."""
    n = naive_ns.size
    day_tz = day_tz or text_tz
    values = np.where(ok, naive_ns, 0)
    strict = _localize(values, text_tz, "NaT")
    unplaced = (strict == _NAT) & ok
    gap = np.zeros(n, dtype=bool)
    ambiguous = np.zeros(n, dtype=bool)
    resolved = np.zeros(n, dtype=bool)
    early = late = None
    if unplaced.any():
        rows = np.flatnonzero(unplaced)
        early = _localize(values[rows], text_tz, np.ones(rows.size, dtype=bool))
        late = _localize(values[rows], text_tz, np.zeros(rows.size, dtype=bool))
        gap[rows] = (early == _NAT) | (late == _NAT)
    if day_tz == text_tz:  # the written date is the local date, whichever instant it is
        day = np.floor_divide(naive_ns, NS_PER_DAY)
        return day, ambiguous, gap, unplaced & ~gap, naive_ns
    instant = np.where(strict == _NAT, 0, strict)
    wall = np.zeros(n, dtype=np.int64)
    placed = ok & ~unplaced
    if placed.any():
        wall[placed] = local_wall_clock(instant[placed], 1, day_tz)
    if unplaced.any():
        rows = np.flatnonzero(unplaced)
        twice = ~gap[rows]
        if twice.any():
            w_early = local_wall_clock(early[twice], 1, day_tz)
            same = (np.floor_divide(w_early, NS_PER_DAY)
                    == local_day_from_instant(late[twice], 1, day_tz))
            wall[rows[twice]] = w_early
            ambiguous[rows[twice][~same]] = True
            resolved[rows[twice][same]] = True
    return np.floor_divide(wall, NS_PER_DAY), ambiguous, gap, resolved, wall


def year_outside(text: pa.Array) -> np.ndarray:
    """Rows of text starting with a four-digit year outside :data:`YEAR_RANGE` (the one range
    check of written time stamps and dates, before any parser can wrap them round)."""
    four_digits = as_bool(pc.fill_null(pc.match_substring_regex(text, r"^\d{4}-"), False))
    if not four_digits.any():
        return four_digits
    year = pc.if_else(pa.array(four_digits), pc.utf8_slice_codeunits(text, 0, 4), "2000")
    year = np.asarray(pc.cast(year, pa.int32()).to_numpy(zero_copy_only=False))
    return four_digits & ((year < YEAR_RANGE[0]) | (year > YEAR_RANGE[1]))


def _parse_iso(text: pa.Array, with_offset: bool):
    """int64 ns since epoch (UTC instants, or naive wall clock), a mask of unparseable rows and
    a mask of rows whose year is outside :data:`YEAR_RANGE` (their ns are 0)."""
    n = len(text)
    out_of_range = year_outside(text)
    if out_of_range.any():
        text = pc.if_else(pa.array(out_of_range),
                          "2000-01-01T00:00:00" + ("Z" if with_offset else ""), text)
    target = pa.timestamp("ns", "UTC") if with_offset else pa.timestamp("ns")
    try:  # fast path: pyarrow refuses anything it cannot hold in ns
        ns = pc.cast(text, target).cast(pa.int64()).to_numpy(zero_copy_only=False)
        return (np.where(out_of_range, 0, np.asarray(ns, dtype=np.int64)),
                np.zeros(n, dtype=bool), out_of_range)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        pass
    series = pd.Series(np.asarray(text.to_numpy(zero_copy_only=False), dtype=object))
    parsed = pd.to_datetime(series, format="ISO8601", utc=True, errors="coerce")
    parsed = parsed.dt.tz_localize(None)  # UTC instants; naive text keeps its wall clock
    bad = parsed.isna().to_numpy() | out_of_range
    ns = parsed.fillna(pd.Timestamp(0)).astype("datetime64[ns]").to_numpy().astype(np.int64)
    return np.where(bad, 0, ns), bad & ~out_of_range, out_of_range


def parse_with_format(text: pa.Array, missing: np.ndarray, fmt: str):
    """Text in a strptime layout ``fmt`` as int64 ns: ``(ns, aware, unparseable, outside)``;
    ``aware`` when ``fmt`` holds ``%z`` (then UTC instants, else naive wall clock)."""
    series = pd.Series(np.asarray(text.to_numpy(zero_copy_only=False), dtype=object))
    series[missing] = None
    aware = "%z" in fmt
    try:
        parsed = pd.to_datetime(series, format=fmt, errors="coerce", utc=aware)
    except ValueError as err:
        raise ColumnError("timestamp", f"timestamp_format {fmt!r} cannot be used: "
                          f"{str(err).splitlines()[0]}") from None
    if aware:
        parsed = parsed.dt.tz_localize(None)
    bad = parsed.isna().to_numpy() & ~missing
    year = parsed.dt.year.to_numpy(dtype=float, na_value=np.nan)
    outside = ~bad & ~missing & ((year < YEAR_RANGE[0]) | (year > YEAR_RANGE[1]))
    usable = ~bad & ~missing & ~outside
    ns = np.zeros(len(series), dtype=np.int64)
    if usable.any():
        ns[usable] = parsed[usable].astype("datetime64[ns]").to_numpy().astype(np.int64)
    return ns, aware, bad, outside


def timestamp_column(arr: pa.Array, tz: str | None, column: str = "timestamp",
                     instants: dict | None = None, *, text_tz: str | None = None,
                     fmt: str | None = None):
    """Local calendar day (int days since 1970-01-01) of each timestamp, and the checks.

    ``tz`` is the zone of the days, ``text_tz`` that of naive times (default ``tz``); ``fmt`` a
    strptime layout of text time stamps (default ISO 8601). ``instants``, when given, receives
    under ``"ns"`` an int64 per row that is equal for equal times (UTC ns, or wall-clock ns of
    naive times; garbage on bad rows) and under ``"resolved"`` the mask of local times that
    happen twice on one local date (see the module doc).
    """
    n = len(arr)
    info = instants if instants is not None else {}
    key = np.zeros(n, dtype=np.int64)
    info["ns"] = key
    info["resolved"] = np.zeros(n, dtype=bool)
    wall = info["wall"] = np.zeros(n, dtype=np.int64)
    text_tz = text_tz or tz
    day_tz = tz or text_tz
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
            zone = day_tz or _column_zone(column, arr.type.tz)
            local = local_wall_clock(raw, unit_ns, zone)
            wall[:] = local * unit_ns
            return np.floor_divide(local, NS_PER_DAY // unit_ns), checks
        naive_ns = raw * unit_ns
        if text_tz is None:
            checks.append(Check(column, ~unusable, lambda i: (
                "timestamps have no time zone: give the site's time zone (--tz ZONE)"), shown))
            return day, checks
        day, ambiguous, gap, info["resolved"], wall[:] = naive_days(naive_ns, ~unusable,
                                                                    text_tz, day_tz)
        return day, checks + _dst_checks(column, ambiguous, gap, text_tz, shown)
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        raise ColumnTypeError(column, arr.type, "ISO 8601 text or a timestamp column")

    text, missing = trimmed_text(arr)
    if fmt is not None:
        return _formatted(text, missing, fmt, column, day_tz, text_tz, key, info, shown)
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
        if day_tz is not None:
            sub_wall = local_wall_clock(utc_ns, 1, day_tz)
            sub_day = np.floor_divide(sub_wall, NS_PER_DAY)
        else:  # the calendar date as written, in the timestamp's own offset
            sub_day, bad = _written_date(sub, bad | far)
            sub_wall = _written_wall(sub, bad | far)
        if rows is None:
            key[:], wall[:] = utc_ns, sub_wall
            day, unparseable, outside.bad = sub_day, bad & ~far, far
        else:
            key[rows], wall[rows] = utc_ns, sub_wall
            day[rows], outside.bad[rows] = sub_day, far
            unparseable[rows] |= bad & ~far
    if naive.any():
        rows = np.flatnonzero(naive)
        naive_ns, bad, far = _parse_iso(text.take(pa.array(rows)), with_offset=False)
        key[rows] = naive_ns
        unparseable[rows] |= bad
        outside.bad[rows] = far
        if text_tz is None:
            no_zone[rows] = ~bad & ~far
        else:
            sub_day, amb, gp, res, sub_wall = naive_days(naive_ns, ~bad & ~far, text_tz,
                                                         day_tz)
            day[rows], ambiguous[rows], gap[rows] = sub_day, amb, gp
            info["resolved"][rows], wall[rows] = res, sub_wall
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
    return day, checks + _dst_checks(column, ambiguous, gap, text_tz, shown)


def _written_date(text: pa.Array, bad: np.ndarray):
    """The calendar date written at the start of ISO text (days since 1970), and ``bad`` with
    the rows whose date is no calendar date added."""
    written = pc.utf8_slice_codeunits(text, 0, 10)
    try:
        day = np.asarray(pc.cast(written, pa.date32()).cast(pa.int32()).to_numpy(
            zero_copy_only=False), dtype=np.int64)
        return np.where(bad, 0, day), bad
    except pa.ArrowInvalid:
        dates = pd.to_datetime(pd.Series(np.asarray(written.to_numpy(zero_copy_only=False),
                                                    dtype=object)).where(~bad, "2000-01-01"),
                               format="%Y-%m-%d", errors="coerce")
        bad = bad | dates.isna().to_numpy()
        day = np.floor_divide(dates.fillna(pd.Timestamp(0)).astype("datetime64[ns]")
                              .to_numpy().astype(np.int64), NS_PER_DAY)
        return np.where(bad, 0, day), bad


def _written_wall(text: pa.Array, bad: np.ndarray) -> np.ndarray:
    """The wall clock [ns] written in ISO text with an offset (the offset removed)."""
    naive = pc.replace_substring_regex(text, r"(?:[Zz]|[+-]\d{2}(?::?\d{2})?)$", "")
    naive = pc.if_else(pa.array(bad), "2000-01-01T00:00:00", naive)
    ns, unparsed, _ = _parse_iso(naive, with_offset=False)
    return np.where(bad | unparsed, 0, ns)


def _formatted(text, missing, fmt, column, day_tz, text_tz, key, info, shown):
    """:func:`timestamp_column` of text in a strptime layout ``fmt``."""
    n = len(text)
    ns, aware, bad, far = parse_with_format(text, missing, fmt)
    key[:] = ns
    ok = ~missing & ~bad & ~far
    day = np.zeros(n, dtype=np.int64)
    ambiguous = np.zeros(n, dtype=bool)
    gap = np.zeros(n, dtype=bool)
    no_zone = np.zeros(n, dtype=bool)
    if aware:
        if day_tz is not None:
            info["wall"][ok] = local_wall_clock(ns[ok], 1, day_tz)
            day[ok] = np.floor_divide(info["wall"][ok], NS_PER_DAY)
        else:
            no_zone = ok  # the offset is known, the calendar of the days is not
    elif text_tz is None:
        no_zone = ok
    else:
        day, ambiguous, gap, info["resolved"], info["wall"][:] = naive_days(ns, ok, text_tz,
                                                                            day_tz)
    checks = [
        Check(column, missing, lambda i: "timestamp is missing", shown),
        Check(column, bad, lambda i: (
            f"cannot parse timestamp {shown(i)!r} with timestamp_format {fmt!r}"), shown),
        Check(column, far, lambda i: (
            f"timestamp {shown(i)!r} is outside the years {YEAR_RANGE[0]}-{YEAR_RANGE[1]} "
            "(a clock fault?)"), shown),
        Check(column, no_zone, lambda i: (
            f"timestamp {shown(i)!r}: give the site's time zone (--tz ZONE, or tz in the "
            "format file)"), shown),
    ]
    return day, checks + _dst_checks(column, ambiguous, gap, text_tz, shown)


def _dst_checks(column: str, ambiguous, gap, tz: str | None, shown) -> list[Check]:
    """Checks of naive local times that happen twice on two local dates (clocks go back) or
    never (they go forward) in zone ``tz``."""
    return [
        Check(column, ambiguous, lambda i: (
            f"ambiguous local time {shown(i)!r} in {tz} (clocks go back: it happens twice, "
            "on two local dates)"), shown),
        Check(column, gap, lambda i: (
            f"local time {shown(i)!r} does not exist in {tz} (clocks go forward)"), shown),
    ]
