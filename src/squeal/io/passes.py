"""Axle passes: read and validate passes files, and place each pass on its local day.

*passes* -- CSV or Parquet, one row per axle pass (also in ``data/README.md``):

- ``timestamp``: ISO 8601 with a UTC offset (``2019-03-01T07:15:02.5+10:30``), or naive local
  time when a time zone ``tz`` is given; in Parquet also a timestamp column;
- ``speed_kmh``: axle-pass speed [km/h], a finite number > 0;
- ``squeal``: ``0``/``1``/``true``/``false`` (any case);
- optional ``level_db`` (number or empty), ``axle_id``, ``train_id``, ``vehicle_id``,
  ``direction``; any other column is kept and ignored.

A vendor's own names and layouts are read through a format file
(:class:`squeal.io.formats.PassesFormat`: the time in one or several columns and a strptime
layout, its zone, Yes/No squeal values or a level and a dB threshold). Several files (paths,
patterns, folders: :func:`squeal.io.inputs.expand_paths`) are read as one site, in order; each
file keeps its own line numbers in every message and reject.

A pass belongs to the *local calendar day* of its timestamp in zone ``tz`` (DST-correct, via the
IANA database in ``tzdata``; a fixed offset such as ``+10:00`` too; :mod:`squeal.io.timestamps`).
Without ``tz``, timestamps must carry an offset and a pass belongs to the date written in its
timestamp.

Repeated rows (:mod:`squeal.io.repeated`): a row equal in every field to an earlier row of its file
is kept and counted -- two axles of one train in one second at one speed are such rows -- unless
the file has an ``axle_id`` column, which then shows it is the same axle of the same train: a
duplicate (a bad row). ``drop_repeats`` drops exact repeats on purpose. The same row in two
files is refused (a copy, or overlapping exports).

Rows are checked by the engine of :mod:`squeal.io.tables` (strict: the first bad row stops with one
located error; lenient: bad rows are set aside with their reasons).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from squeal.errors import InputError, SquealError
from squeal.io import manifest
from squeal.io.formats import PassesFormat
from squeal.io.inputs import expand_paths
from squeal.io.repeated import DUPLICATE_REASON, copies_across_files, repeated_rows
from squeal.io.tables import (
    EPOCH,
    Check,
    ColumnError,
    ColumnTypeError,
    Source,
    apply_checks,
    as_array,
    as_bool,
    column_names,
    null_mask,
    numeric_column,
    open_table,
    shown_path,
    text_at,
    trimmed_text,
)
from squeal.io.timestamps import (
    check_time_zone,
    timestamp_column,
)

REQUIRED_PASS_COLUMNS = ("timestamp", "speed_kmh", "squeal")
#: Default ceiling of a plausible axle-pass speed [km/h]: above any train on a curve tight
#: enough to squeal (an assumption, documented in data/README.md); faster rows are bad rows.
MAX_SPEED_KMH = 250.0
OPTIONAL_PASS_COLUMNS = ("level_db", "axle_id", "train_id", "vehicle_id", "direction")
PLAIN = PassesFormat()

_SQUEAL_WORDS = ("0", "1", "true", "false")


def squeal_column(arr: pa.Array, column: str = "squeal", true_values=None,
                  false_values=None) -> tuple[np.ndarray, list[Check]]:
    """Squeal of each row and the checks: 0/1/true/false (any case), or -- given -- one of
    ``true_values`` / ``false_values`` (matched after trimming, in any case)."""
    shown = text_at(arr)
    words = ("0", "1", "true", "false") if true_values is None else (
        *true_values, *false_values)
    trues = ("1", "true") if true_values is None else tuple(true_values)
    if true_values is None and pa.types.is_boolean(arr.type):
        missing = null_mask(arr)
        values = as_bool(pc.fill_null(arr, False))
        invalid = np.zeros(len(arr), dtype=bool)
    elif true_values is None and (pa.types.is_integer(arr.type)
                                  or pa.types.is_floating(arr.type)):
        missing = null_mask(arr)
        numbers = np.asarray(pc.fill_null(pc.cast(arr, pa.float64()), 0.0).to_numpy(), float)
        invalid = ~missing & (numbers != 0) & (numbers != 1)
        values = numbers == 1
    elif (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)
          or true_values is not None):
        if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
            try:
                arr = pc.cast(arr, pa.string())
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                raise ColumnTypeError(column, arr.type, "text") from None
        text, missing = trimmed_text(arr)
        lower = pc.utf8_lower(text)
        allowed = pa.array([w.lower() for w in words])
        invalid = ~missing & ~as_bool(pc.fill_null(pc.is_in(lower, value_set=allowed), False))
        values = as_bool(pc.fill_null(pc.is_in(
            lower, value_set=pa.array([w.lower() for w in trues])), False))
    else:
        raise ColumnTypeError(column, arr.type, "0/1 or true/false")
    listed = ", ".join(words[:-1]) + " or " + words[-1]
    return values, [
        Check(column, missing, lambda i: f"{column} is missing", shown),
        Check(column, invalid, lambda i: f"{column} must be {listed}, got {shown(i)!r}", shown),
    ]


def level_squeal(arr: pa.Array, column: str, threshold_db: float):
    """Squeal of each row from its level [dB]: level >= ``threshold_db``; and the checks."""
    level, checks = numeric_column(arr, column, positive=False, allow_missing=False)
    with np.errstate(invalid="ignore"):
        return np.nan_to_num(level, nan=-np.inf) >= threshold_db, checks


@dataclass
class FileAccount:
    """Rows read and rejected from one passes file."""

    file: str
    n_read: int
    n_rejected: int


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
        Which rows of the files (in order, file after file) are good.
    n_read : int
        Rows read (good + rejected; for CSV including rows with the wrong field count).
    rejects : list of tuple
        ``(file, line, column, reason, value)`` of each rejected row (lenient mode; exact
        repeats dropped with ``drop_repeats`` in either mode).
    source : Source
        The (first) table as read.
    n_duplicate : int
        Rejected rows that repeat an earlier row of the same axle (an ``axle_id`` column).
    n_repeated : int
        Good rows equal in every field to an earlier row of their file, kept.
    n_repeats_dropped : int
        Rows equal in every field to an earlier row, dropped (``drop_repeats``).
    n_resolved : int
        Naive local times in a repeated hour counted on their (certain) local date.
    files : list of FileAccount
        Rows read and rejected per file, in the order read.
    sources : list of Source
        Every file's table.
    """

    day: np.ndarray
    speed_kmh: np.ndarray
    squeal: np.ndarray
    good: np.ndarray
    n_read: int
    rejects: list
    source: Source
    n_duplicate: int = 0
    n_repeated: int = 0
    n_repeats_dropped: int = 0
    n_resolved: int = 0
    files: list = field(default_factory=list)
    sources: list = field(default_factory=list)


def _optional(fmt_name: str | None, default: str, names, path) -> str | None:
    """The column of an optional field: named by the format (then required), else the plain
    layout's name when the file has it."""
    if fmt_name is not None:
        if fmt_name not in names:
            raise InputError(path, f"missing column {fmt_name!r} (named by the format file)",
                             line=1, column=fmt_name)
        return fmt_name
    return default if default in names else None


def time_array(table: pa.Table, fmt: PassesFormat) -> pa.Array:
    """The time column, or the format's columns joined with one space (as text)."""
    if len(fmt.timestamp) == 1:
        return as_array(table[fmt.timestamp[0]])
    parts = []
    for name in fmt.timestamp:
        arr = as_array(table[name])
        if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
            try:
                arr = pc.cast(arr, pa.string())
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                raise ColumnTypeError(name, arr.type, "text") from None
        parts.append(pc.utf8_trim_whitespace(arr))
    return pc.binary_join_element_wise(*parts, " ")


@dataclass
class FirstSite:
    """The site the first row of a one-site read names, and where (its file and line): every
    later row, in any of the run's passes or weather files, must name the same site."""

    value: str | None = None
    path: Path | None = None
    line: int | None = None
    unit: str = "line"


#: What to do about a second site: the plain layout can be read as a network.
BY_SITE_HINT = "give --by site for one table per site, or one site's rows"
#: ... and a vendor layout (a format file) only one site at a time.
ONE_AT_A_TIME_HINT = ("a format file's layout is read one site at a time: give one site's "
                      "rows (a network is read from the plain layout, data/README.md "
                      "section 3)")


def one_site_check(source: Source, column: str, seen: FirstSite | None = None,
                   hint: str = BY_SITE_HINT) -> Check:
    """Rows whose site differs from the first row's (of this file, or of an earlier file of
    the run: ``seen``, updated here): a one-site read never pools two sites. ``hint`` says
    what to do instead."""
    seen = FirstSite() if seen is None else seen
    arr = as_array(source.table[column])
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        arr = pc.cast(arr, pa.string())
    text, missing = trimmed_text(arr)
    values = np.asarray(text.to_numpy(zero_copy_only=False), dtype=object)
    present = np.flatnonzero(~missing)
    if seen.value is None and present.size:
        seen.value = values[present[0]]
        seen.path, seen.line = source.path, int(source.locations(present[:1])[0])
        seen.unit = "row" if source.kind == "parquet" else "line"
    other = (~missing & (values != seen.value) if seen.value is not None
             else np.zeros(len(values), dtype=bool))
    where = f"{seen.unit} {seen.line}"
    if seen.path != source.path:
        where = (f"{shown_path(seen.path)}:{seen.line}" if seen.unit == "line"
                 else f"{shown_path(seen.path)} {where}")
    shown = text_at(arr)
    return Check(column, other, lambda i: (
        f"a second site {values[i]!r} ({where} has {seen.value!r}): {hint}"), shown)


def _validated_file(path: Path, tz, lenient, check_optional, max_speed_kmh,
                    fmt: PassesFormat, drop_repeats: bool, seen: FirstSite) -> PassArrays:
    expected_rows = manifest.expected_rows(path)
    names = column_names(path, "passes")
    axle = _optional(fmt.axle_id, "axle_id", names, path)
    train = _optional(fmt.train_id, "train_id", names, path)
    site = _optional(fmt.site, "site", names, path)
    wanted = {*fmt.required(), *(c for c in (axle, train, site) if c)}
    if check_optional and "level_db" in names:
        wanted.add("level_db")
    source = open_table(path, fmt.required(), "passes", lenient,
                        parquet_columns=[c for c in names if c in wanted])
    table = source.table
    info: dict = {}
    try:
        day, checks = timestamp_column(time_array(table, fmt), tz, column=fmt.timestamp_name,
                                       instants=info, text_tz=fmt.tz,
                                       fmt=fmt.timestamp_format)
        speed, speed_checks = numeric_column(as_array(table[fmt.speed_kmh]), fmt.speed_kmh,
                                             positive=True, allow_missing=False,
                                             maximum=max_speed_kmh,
                                             maximum_option="--max-speed-kmh")
        if fmt.squeal_level_db is not None:
            squeal, squeal_checks = level_squeal(as_array(table[fmt.squeal_level_db]),
                                                 fmt.squeal_level_db, fmt.squeal_threshold_db)
        else:
            squeal, squeal_checks = squeal_column(as_array(table[fmt.squeal]), fmt.squeal,
                                                  fmt.squeal_true, fmt.squeal_false)
        checks += speed_checks + squeal_checks
        if site is not None:
            checks.append(one_site_check(source, site, seen, BY_SITE_HINT if fmt.path is None
                                         else ONE_AT_A_TIME_HINT))
        if check_optional and "level_db" in table.column_names \
                and fmt.squeal_level_db != "level_db":
            _, level_checks = numeric_column(as_array(table["level_db"]), "level_db",
                                             positive=False, allow_missing=True)
            checks += level_checks
    except ColumnError as err:
        raise InputError(source.path, err.message, column=err.column) from None
    repeat, duplicate = repeated_rows(source, info["ns"], speed, squeal,
                                      identity=axle is not None and not drop_repeats,
                                      identity_columns=[c for c in (axle, train) if c])
    checks.append(duplicate)
    good = apply_checks(source, checks, lenient)
    n_read = table.num_rows + len(source.skipped_lines)
    if expected_rows is not None and expected_rows != n_read:
        raise SquealError(f"{path}: {n_read} rows read but its campaign manifest lists "
                          f"{expected_rows}")
    n_dropped = 0
    if drop_repeats:
        dropped = good & repeat.repeat
        n_dropped = int(dropped.sum())
        if n_dropped:
            rows = np.flatnonzero(dropped)
            unit = "row" if source.kind == "parquet" else "line"
            firsts = source.locations(repeat.first_of[rows])
            for loc, first in zip(source.locations(rows).tolist(), firsts.tolist(),
                                  strict=True):
                source.rejects.append((shown_path(path), int(loc), None,
                                       f"exact repeat of {unit} {first}: dropped "
                                       "(--drop-repeats)", ""))
            good = good & ~dropped
    n_repeated = 0 if drop_repeats or axle is not None else int((good & repeat.repeat).sum())
    resolved = int((info["resolved"] & good).sum())
    n_duplicate = sum(1 for r in source.rejects if str(r[3]).startswith(DUPLICATE_REASON))
    return PassArrays(day=day[good], speed_kmh=speed[good], squeal=squeal[good], good=good,
                      n_read=n_read, rejects=source.rejects, source=source,
                      n_duplicate=n_duplicate, n_repeated=n_repeated,
                      n_repeats_dropped=n_dropped, n_resolved=resolved,
                      files=[FileAccount(shown_path(path), n_read, int(n_read - good.sum()))],
                      sources=[source]), info["ns"]


def validated_passes(passes_path, tz: str | None = None, lenient: bool = False,
                     check_optional: bool = False, max_speed_kmh: float = MAX_SPEED_KMH,
                     fmt: PassesFormat | None = None,
                     drop_repeats: bool = False, site: FirstSite | None = None) -> PassArrays:
    """Read and validate passes files; return the good passes as arrays (see module doc).

    ``passes_path`` is a file, a folder, a pattern, or a sequence of them
    (:func:`squeal.io.inputs.expand_paths`), read as one site in order; ``fmt`` the layout of
    the files (:class:`squeal.io.formats.PassesFormat`; default the plain layout). The required
    columns are always checked; ``level_db`` only when ``check_optional``. A speed above
    ``max_speed_kmh`` [km/h] makes a bad row; see the module doc for repeated rows. A
    ``site`` column must name one site in every file (``site``, a :class:`FirstSite` shared
    with the weather's read, is the first named).
    """
    tz = check_time_zone(tz)
    fmt = fmt or PLAIN
    files = expand_paths(passes_path)
    site = FirstSite() if site is None else site
    parts, keys = [], []
    for path in files:
        part, key = _validated_file(path, tz, lenient, check_optional, max_speed_kmh, fmt,
                                    drop_repeats, site)
        parts.append(part)
        keys.append(key)
    if len(parts) == 1:
        return parts[0]
    copies_across_files([p.source for p in parts], keys, [p.good for p in parts])
    return PassArrays(
        day=np.concatenate([p.day for p in parts]),
        speed_kmh=np.concatenate([p.speed_kmh for p in parts]),
        squeal=np.concatenate([p.squeal for p in parts]),
        good=np.concatenate([p.good for p in parts]),
        n_read=sum(p.n_read for p in parts),
        rejects=[r for p in parts for r in p.rejects], source=parts[0].source,
        n_duplicate=sum(p.n_duplicate for p in parts),
        n_repeated=sum(p.n_repeated for p in parts),
        n_repeats_dropped=sum(p.n_repeats_dropped for p in parts),
        n_resolved=sum(p.n_resolved for p in parts),
        files=[f for p in parts for f in p.files], sources=[p.source for p in parts])


def read_passes(passes_path, tz: str | None = None, lenient: bool = False,
                max_speed_kmh: float = MAX_SPEED_KMH, fmt: PassesFormat | None = None):
    """The good passes of the files as a DataFrame: every column of the files, parsed.

    Columns: ``timestamp`` (as in the file: text for CSV), ``local_date`` (datetime64[ns], the
    local calendar day), ``speed_kmh`` (float), ``squeal`` (bool), and every other column of the
    file (optional and extra columns are kept; CSV columns as text). Several files: their
    frames one after the other.
    """
    import pandas as pd

    arrays = validated_passes(passes_path, tz, lenient, check_optional=True,
                              max_speed_kmh=max_speed_kmh, fmt=fmt)
    frames, start = [], 0
    fmt = fmt or PLAIN
    for source in arrays.sources:
        n = source.table.num_rows
        good = arrays.good[start:start + n]
        start += n
        table = open_table(source.path, fmt.required(), "passes", lenient=True).table
        frames.append(table.filter(pa.array(good)).to_pandas())
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    frame["speed_kmh"] = arrays.speed_kmh
    frame["squeal"] = arrays.squeal
    frame.insert(1, "local_date", (EPOCH + arrays.day).astype("datetime64[ns]"))
    return frame
