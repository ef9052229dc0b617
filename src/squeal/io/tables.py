"""Tables read from users' files, with every row located: the core under every reader.

A reader (:mod:`squeal.io.passes`, :mod:`squeal.io.weather`) opens its file with :func:`open_table`
(CSV read as text columns, or Parquet), turns each column into values plus a list of
:class:`Check` (rows where the column is bad and how to say why), and hands them to
:func:`apply_checks` -- the one strict/lenient engine: strict mode stops at the first bad row
with one :class:`~squeal.errors.InputError` naming file, line (Parquet: row, first = 1) and
column; lenient mode records every bad row in the rejects table
(``file, line, column, reason, value``) and keeps the rest. :func:`check_daily_duplicates` is
the one routine for a calendar date given more than once.

CSV files must be comma-separated UTF-8 (a BOM and CRLF line endings are fine). Validation is
vectorised (pyarrow compute and numpy over whole columns); only when a column fails does the
code go back to find the first bad row for the message.
"""

from __future__ import annotations

import codecs
import csv
import io
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from squeal.errors import InputError, SquealError

NS_PER_DAY = 86_400 * 10**9
EPOCH = np.datetime64("1970-01-01", "D")
_HEAD_BYTES = 1 << 16
#: Years a timestamp or date may fall in (what int64 nanoseconds since 1970 can hold).
YEAR_RANGE = (1678, 2261)
NS_RANGE = (pd.Timestamp(f"{YEAR_RANGE[0]}-01-01").value,
            pd.Timestamp(f"{YEAR_RANGE[1]}-12-31T23:59:59.999999999").value)
UNIT_NS = {"s": 10**9, "ms": 10**6, "us": 10**3, "ns": 1}


class RowError(InputError):
    """An :class:`InputError` located by row of a Parquet file (first row = 1), not by line."""

    def __str__(self) -> str:
        where = f"{self.path}: row {self.line}"
        if self.column is not None:
            where += f": column {self.column}"
        return f"{where}: {self.message}"


class ColumnError(Exception):
    """A whole column is unusable (its type, its time zone); the caller adds the file."""

    def __init__(self, column: str, message: str):
        self.column = column
        self.message = message
        super().__init__(message)


class ColumnTypeError(ColumnError):
    """A column whose (Parquet) type cannot hold what it should."""

    def __init__(self, column: str, arrow_type, expected: str):
        super().__init__(column, f"has type {arrow_type}, expected {expected}")


# --------------------------------------------------------------------------------------------
# Opening a table (CSV read as text columns, or Parquet), with locations of rows
# --------------------------------------------------------------------------------------------

@dataclass
class Source:
    """A table read from ``path`` plus what is needed to say where a row came from."""

    path: Path
    kind: str  # "csv" or "parquet"
    table: pa.Table
    columns: list[str]
    rejects: list = field(default_factory=list)  # (file, line, column, reason, value)
    skipped_lines: set = field(default_factory=set)  # CSV lines dropped before parsing
    pending: InputError | None = None  # strict mode: a wrong-width row, raised in order
    wrong_width: list = field(default_factory=list)  # (line, fields) of rows of wrong width
    _lines: np.ndarray | None = None

    def locations(self, rows: np.ndarray) -> np.ndarray:
        """Line numbers (CSV, header = 1) or 1-based row numbers (Parquet) of ``rows``."""
        rows = np.asarray(rows, dtype=np.int64)
        if self.kind == "parquet":
            return rows + 1
        if self._lines is None:
            starts, widths = csv_records(self.path.read_bytes())
            self._lines = starts[1:][widths[1:] == len(self.columns)]
        return self._lines[rows]

    def error(self, row: int, column, message: str) -> InputError:
        where = int(self.locations(np.array([row]))[0])
        cls = RowError if self.kind == "parquet" else InputError
        return cls(self.path, message, line=where, column=column)


def csv_records(raw: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Start line and number of fields of every record of a CSV file, the header first.

    The one definition of "line" behind every message and rejects file: lines end at LF, CRLF
    or a lone CR (as the CSV parser splits them); a line is numbered from 1; a record is
    numbered by the line where it starts (a quoted field may span lines); empty lines are not
    records. Files without quotes or lone CRs are scanned with numpy, others with :mod:`csv`.
    """
    raw = raw.removeprefix(codecs.BOM_UTF8)
    buf = np.frombuffer(raw, dtype=np.uint8)
    after_cr = np.flatnonzero(buf == 13) + 1
    lone_cr = bool(after_cr.size) and (after_cr[-1] >= buf.size
                                       or not np.all(buf[after_cr] == 10))
    if b'"' not in raw and not lone_cr:
        newlines = np.flatnonzero(buf == 10)
        starts = np.concatenate([[0], newlines + 1])
        ends = np.concatenate([newlines, [buf.size]])
        last = (buf[np.clip(ends - 1, 0, max(buf.size - 1, 0))] if buf.size
                else np.zeros(0, np.uint8))
        length = ends - starts - ((ends > starts) & (last == 13))
        nonempty = np.flatnonzero(length > 0)
        commas = np.flatnonzero(buf == 44)
        per_line = np.bincount(np.searchsorted(starts, commas, side="right") - 1,
                               minlength=starts.size)
        return (nonempty + 1).astype(np.int64), (per_line[nonempty] + 1).astype(np.int64)
    text = raw.decode("utf-8", errors="replace")
    reader = csv.reader(io.StringIO(text, newline=""))
    starts_list, widths_list, before = [], [], 0
    try:
        for record in reader:
            if record:
                starts_list.append(before + 1)
                widths_list.append(len(record))
            before = reader.line_num
    except csv.Error as err:
        raise ValueError(f"line {before + 1}: {err}") from None
    return np.array(starts_list, dtype=np.int64), np.array(widths_list, dtype=np.int64)


def _unbroken_record_lines(raw: bytes) -> np.ndarray | None:
    """Line numbers of the non-empty lines, when no record can span lines (no lone CR, and an
    even number of quote characters on every line) -- then they are :func:`csv_records`'s
    start lines, found without parsing fields. Else None."""
    raw = raw.removeprefix(codecs.BOM_UTF8)
    buf = np.frombuffer(raw, dtype=np.uint8)
    after_cr = np.flatnonzero(buf == 13) + 1
    if after_cr.size and (after_cr[-1] >= buf.size or not np.all(buf[after_cr] == 10)):
        return None
    newlines = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], newlines + 1])
    quotes = np.flatnonzero(buf == 34)
    if quotes.size and np.any(np.bincount(np.searchsorted(starts, quotes, side="right") - 1,
                                          minlength=starts.size) % 2):
        return None
    ends = np.concatenate([newlines, [buf.size]])
    last = buf[np.clip(ends - 1, 0, max(buf.size - 1, 0))] if buf.size else np.zeros(0, np.uint8)
    length = ends - starts - ((ends > starts) & (last == 13))
    return (np.flatnonzero(length > 0) + 1).astype(np.int64)


def line_of_byte(raw: bytes, offset: int) -> int:
    """Physical line (1-based; LF, CRLF or lone CR end a line) of byte ``offset``."""
    part = raw[:offset]
    return part.count(b"\n") + part.count(b"\r") - part.count(b"\r\n") + 1


def sniff(path: Path, what: str) -> bytes:
    """The first bytes of an input file; a missing, non-file or unreadable path is an error."""
    try:
        if not path.exists():
            raise InputError(path, f"{what} file not found")
        if not path.is_file():
            raise InputError(path, f"{what} path is not a file")
        with path.open("rb") as f:
            head = f.read(_HEAD_BYTES)
    except OSError as err:
        raise InputError(path, f"cannot read {what} file: {err.strerror or err}") from None
    if not head.strip().removeprefix(codecs.BOM_UTF8).strip():
        raise InputError(path, "file is empty")
    return head


def is_parquet(head: bytes) -> bool:
    return head[:4] == b"PAR1"


def header_fields(path: Path, head: bytes, raw: bool = False):
    """Column names of a CSV header, whitespace stripped (``raw``: also as written)."""
    if head[:2] in (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE):
        raise InputError(path, "UTF-16 text: save the file as UTF-8 (comma-separated)")
    if b"\x00" in head:
        raise InputError(path, "binary data (NUL bytes), not a CSV text file")
    decoder = codecs.getincrementaldecoder("utf-8")()
    try:
        text = decoder.decode(head.removeprefix(codecs.BOM_UTF8), final=False)
    except UnicodeDecodeError as err:
        line = head[: err.start].count(b"\n") + 1
        raise InputError(path, "not UTF-8 text (binary data?)", line=line) from None
    try:
        raw_names = next((r for r in csv.reader(io.StringIO(text, newline="")) if r), [""])
    except csv.Error as err:
        raise InputError(path, f"cannot read the header: {err}", line=1) from None
    names = [n.strip() for n in raw_names]
    if len(names) == 1:
        for delim, label in ((";", "semicolon"), ("\t", "tab"), ("|", "pipe")):
            if delim in names[0]:
                raise InputError(path, f"header has one column but contains {label}s: "
                                 "the file must be comma-separated", line=1)
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise InputError(path, f"column {duplicated[0]!r} appears twice in the header", line=1,
                         column=duplicated[0])
    return (raw_names, names) if raw else names


def _require(path: Path, names: Sequence[str], required: Sequence[str]) -> None:
    for col in required:
        if col not in names:
            shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
            raise InputError(path, f"missing column {col!r} (header has: {shown})", line=1,
                             column=col)


def _locate_undecodable_line(path: Path) -> int | None:
    raw = path.read_bytes()
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as err:
        return line_of_byte(raw, err.start)
    return None


def shown_path(path) -> str:
    """A file name as text that can be written anywhere: bytes of a name that are not UTF-8
    (a latin-1 name, held by Python as surrogates) as ``\\xe9`` escapes."""
    text = str(path)
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def column_names(path, what: str) -> list[str]:
    """The column names of a CSV header (whitespace stripped) or a Parquet schema."""
    path = Path(path)
    head = sniff(path, what)
    if is_parquet(head):
        try:
            return list(pq.read_schema(arrow_file(path)).names)
        except (pa.ArrowException, OSError) as err:
            raise InputError(path, f"cannot read Parquet file: {err}") from None
    return header_fields(path, head)


def arrow_file(path: Path):
    """``path`` as pyarrow opens it: the path text, or an open file where the name is not
    UTF-8 (a latin-1 name read by Python as surrogates, which pyarrow cannot encode)."""
    text = str(path)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return pa.OSFile(os.fsencode(path))
    return text


#: Bytes per block of Arrow's CSV reader (one block per parse task).
_CSV_BLOCK_BYTES = 1 << 24


def open_table(path, required: Sequence[str], what: str, lenient: bool,
                parquet_columns: Sequence[str] | None = None) -> Source:
    """Read ``path`` (CSV as text columns, or Parquet) and check its header.

    Only the columns in ``parquet_columns`` are converted (all when None), whatever the format.
    """
    path = Path(path)
    head = sniff(path, what)
    if is_parquet(head):
        try:
            schema = pq.read_schema(arrow_file(path))
            names = list(schema.names)
            repeated = sorted({n for n in names if names.count(n) > 1})
            if repeated:
                raise InputError(path, f"column {repeated[0]!r} appears twice",
                                 column=repeated[0])
            _require(path, names, required)
            wanted = names if parquet_columns is None else [
                c for c in names if c in parquet_columns]
            table = pq.read_table(arrow_file(path), columns=wanted)
        except InputError:
            raise
        except (pa.ArrowException, OSError) as err:
            raise InputError(path, f"cannot read Parquet file: {err}") from None
        if table.num_rows == 0:
            raise InputError(path, "file has a header but no rows")
        return Source(path, "parquet", table, names)

    raw_names, names = header_fields(path, head, raw=True)
    _require(path, names, required)
    as_written = dict(zip(names, raw_names, strict=True))
    bad_rows: list = []

    def on_invalid_row(row) -> str:
        bad_rows.append(row)
        return "skip"

    quoted = has_cr = False
    with path.open("rb") as f:
        for block in iter(lambda: f.read(_CSV_BLOCK_BYTES), b""):
            quoted = quoted or b'"' in block
            has_cr = has_cr or b"\r" in block
    # Arrow parses one block per thread: a file of one block gains nothing from its CPU pool,
    # so it is read on this thread (fewer native threads alive at exit; see squeal.__main__).
    use_threads = path.stat().st_size > _CSV_BLOCK_BYTES
    kept = names if parquet_columns is None else [c for c in names if c in parquet_columns]
    try:
        table = pacsv.read_csv(
            arrow_file(path),
            read_options=pacsv.ReadOptions(block_size=_CSV_BLOCK_BYTES,
                                          use_threads=use_threads),
            parse_options=pacsv.ParseOptions(invalid_row_handler=on_invalid_row,
                                             newlines_in_values=quoted),
            convert_options=pacsv.ConvertOptions(
                column_types={n: pa.string() for n in raw_names},
                strings_can_be_null=False, quoted_strings_can_be_null=False,
                include_columns=[as_written[c] for c in kept],
            ),
        )
    except pa.ArrowInvalid as err:
        text = str(err)
        if "UTF8" in text or "utf8" in text or "UTF-8" in text:
            raise InputError(path, "not UTF-8 text (binary data?)",
                             line=_locate_undecodable_line(path)) from None
        raise InputError(path, f"cannot parse CSV: {text}") from None
    table = table.rename_columns(kept)
    source = Source(path, "csv", table, names)
    if bad_rows or quoted or has_cr:
        source_lines(source, len(bad_rows))
    if bad_rows:
        wrong = source.wrong_width
        if not lenient:  # raised later, unless a row before it is bad for another reason
            line, width = wrong[0]
            source.pending = InputError(
                path, f"expected {len(names)} comma-separated fields, got {width}", line=line)
        else:
            for line, width in wrong:
                source.rejects.append((shown_path(path), line, None,
                                       f"expected {len(names)} fields, got {width}", ""))
        source.skipped_lines = {line for line, _ in wrong}
        if table.num_rows == 0:
            line, width = wrong[0]
            raise InputError(path, f"no row has the {len(names)} comma-separated fields of the "
                             f"header (this one has {width}): is the file comma-separated?",
                             line=line)
    if table.num_rows == 0:
        raise InputError(path, "file has a header but no rows")
    return source


def source_lines(source: Source, n_invalid: int) -> None:
    """Locate every row of a CSV source (:func:`csv_records`) and check that the parser saw
    the same records; a file where they disagree is refused rather than misnumbered."""
    raw = source.path.read_bytes()
    simple = _unbroken_record_lines(raw) if n_invalid == 0 else None
    if simple is not None:  # no record spans lines: each non-empty line is one record
        if simple.size - 1 != source.table.num_rows:
            raise InputError(source.path, "cannot tell where each row starts (a quote, or a "
                             "line end inside a field?): save the file as plain "
                             "comma-separated text")
        source._lines = simple[1:]
        return
    try:
        starts, widths = csv_records(raw)
    except ValueError as err:
        raise InputError(source.path, f"cannot parse CSV: {err}") from None
    n = len(source.columns)
    data_starts, data_widths = starts[1:], widths[1:]
    wrong = data_widths != n
    if (int((~wrong).sum()) != source.table.num_rows or int(wrong.sum()) != n_invalid):
        raise InputError(source.path, "cannot tell where each row starts (a quote, or a line "
                         "end inside a field?): save the file as plain comma-separated text")
    source._lines = data_starts[~wrong]
    source.wrong_width = list(zip(data_starts[wrong].tolist(), data_widths[wrong].tolist(),
                                  strict=True))


# --------------------------------------------------------------------------------------------
# Column checks
# --------------------------------------------------------------------------------------------

@dataclass
class Check:
    """Rows where ``column`` is bad, and how to say why for row i."""

    column: str
    bad: np.ndarray
    reason: Callable[[int], str]
    value: Callable[[int], str]


def as_array(col) -> pa.Array:
    """One contiguous array; dictionary-encoded columns (pandas categoricals) decoded."""
    arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    return arr.dictionary_decode() if pa.types.is_dictionary(arr.type) else arr


def text_at(arr: pa.Array) -> Callable[[int], str]:
    return lambda i: "" if arr[i].as_py() is None else str(arr[i].as_py())


def null_mask(arr: pa.Array) -> np.ndarray:
    if arr.null_count == 0:
        return np.zeros(len(arr), dtype=bool)
    return np.asarray(pc.is_null(arr).to_numpy(zero_copy_only=False), dtype=bool)


def as_bool(arr) -> np.ndarray:
    return np.asarray(as_array(arr).to_numpy(zero_copy_only=False), dtype=bool)


def trimmed_text(arr: pa.Array) -> tuple[pa.Array, np.ndarray]:
    """Whitespace-trimmed text and the mask of empty/missing cells."""
    text = pc.utf8_trim_whitespace(arr)
    empty = as_bool(pc.fill_null(pc.equal(text, ""), True))
    return text, empty


def parse_float_text(text: pa.Array, empty: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Floats from text; NaN where empty; second result marks non-numeric text."""
    filled = pc.if_else(pa.array(empty), pa.scalar("nan"), text)
    try:
        values = pc.cast(filled, pa.float64()).to_numpy(zero_copy_only=False)
        return np.asarray(values, dtype=float), np.zeros(len(text), dtype=bool)
    except pa.ArrowInvalid:
        series = pd.Series(np.asarray(filled.to_numpy(zero_copy_only=False), dtype=object))
        values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
        return values, np.isnan(values) & ~empty & ~series.str.lower().isin(["nan"]).to_numpy()


def numeric_column(arr: pa.Array, column: str, positive: bool, allow_missing: bool,
                   maximum: float | None = None, maximum_option: str = ""):
    """Float values of a number column and its checks (``maximum``: values above it are bad;
    ``maximum_option`` names the option that sets it, for the message)."""
    shown = text_at(arr)
    checks = []
    if pa.types.is_integer(arr.type) or pa.types.is_floating(arr.type) \
            or pa.types.is_decimal(arr.type):
        missing = null_mask(arr)
        values = np.asarray(pc.cast(arr, pa.float64()).to_numpy(zero_copy_only=False), float)
        non_numeric = np.zeros(len(arr), dtype=bool)
    elif pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type):
        text, missing = trimmed_text(arr)
        values, non_numeric = parse_float_text(text, missing)
    else:
        raise ColumnTypeError(column, arr.type, "numbers")
    if not allow_missing:
        checks.append(Check(column, missing, lambda i: f"{column} is missing", shown))
    checks.append(Check(column, non_numeric, lambda i: f"not a number: {shown(i)!r}", shown))
    numeric = ~missing & ~non_numeric
    with np.errstate(invalid="ignore"):
        not_finite = numeric & ~np.isfinite(values)
        checks.append(Check(column, not_finite,
                             lambda i: f"not a finite number: {shown(i)!r}", shown))
        if positive:
            checks.append(Check(column, numeric & np.isfinite(values) & ~(values > 0),
                                 lambda i: f"{column} must be > 0, got {shown(i)}", shown))
        if maximum is not None:
            option = f" ({maximum_option})" if maximum_option else ""
            checks.append(Check(column, numeric & np.isfinite(values) & (values > maximum),
                                lambda i: f"{column} {shown(i)} is above the ceiling "
                                f"{maximum:g}{option}", shown))
    return values, checks


def apply_checks(source: Source, checks: list[Check], lenient: bool) -> np.ndarray:
    """Mask of good rows. Strict: raise at the first bad row. Lenient: record rejects."""
    n = source.table.num_rows
    failing = [k for k, c in enumerate(checks) if c.bad.any()]
    if not failing:
        if source.pending is not None:
            raise source.pending
        return np.ones(n, dtype=bool)
    first_bad = np.full(n, -1, dtype=np.int64)  # index of the first failing check per row
    for k in reversed(failing):
        first_bad[checks[k].bad] = k
    bad_rows = np.flatnonzero(first_bad >= 0)
    if not lenient:
        row = int(bad_rows[0])
        check = checks[first_bad[row]]
        error = source.error(row, check.column, check.reason(row))
        if source.pending is not None and source.pending.line < error.line:
            raise source.pending
        raise error
    where = source.locations(bad_rows)
    for row, loc in zip(bad_rows.tolist(), where.tolist(), strict=True):
        check = checks[first_bad[row]]
        source.rejects.append((shown_path(source.path), int(loc), check.column, check.reason(row),
                               check.value(row)))
    good = np.ones(n, dtype=bool)
    good[bad_rows] = False
    return good


# --------------------------------------------------------------------------------------------
# Rejected rows and repeated dates
# --------------------------------------------------------------------------------------------

def empty_rejects() -> pd.DataFrame:
    """An empty table of rejected rows (the layout of every ``rejects`` table)."""
    return pd.DataFrame({
        "file": pd.Series(dtype=object), "line": pd.Series(dtype="Int64"),
        "column": pd.Series(dtype=object), "reason": pd.Series(dtype=object),
        "value": pd.Series(dtype=object),
    })


def rejects_table(rejects: list) -> pd.DataFrame:
    """``(file, line, column, reason, value)`` tuples as a rejects table."""
    return pd.DataFrame(rejects, columns=empty_rejects().columns) if rejects else empty_rejects()


def check_daily_duplicates(path, days: pd.DataFrame, lenient: bool,
                           rejects: list | None = None) -> pd.DataFrame:
    """Collapse repeated dates; a date given twice with different RH is a conflict.

    The one routine for repeated dates, within a file and across files. ``days`` has columns
    ``date``, ``rh_percent`` and ``line`` (missing where rows have no line, e.g. daily means
    of sub-daily files), and optionally ``file`` (default ``path``). Identical repeats are
    merged. Conflicting repeats raise :class:`~squeal.errors.InputError` naming both lines
    (within a file) or :class:`~squeal.errors.SquealError` naming both files, or, when
    ``lenient``, are all dropped (that day then has no weather) and appended to ``rejects``.
    """
    dup = days["date"].duplicated(keep=False)
    if not dup.any():
        return days
    files = days["file"] if "file" in days.columns else pd.Series(str(path), index=days.index)
    spread = days[dup].groupby("date")["rh_percent"].agg(lambda s: s.max() - s.min())
    conflicting = spread.index[spread.to_numpy() > 1e-9]
    if len(conflicting):
        clash = days[days["date"].isin(conflicting)].sort_values("line", kind="stable")
        if not lenient:
            first = clash.iloc[0]
            same_day = clash[clash["date"] == first["date"]]
            other = same_day.iloc[1]
            where = files.loc[same_day.index].unique()
            if len(where) > 1:
                raise SquealError(f"weather files disagree about {first['date']:%Y-%m-%d}: "
                                  + " vs ".join(where))
            raise InputError(
                where[0],
                f"date {first['date']:%Y-%m-%d} given twice with different rh_percent "
                f"({first['rh_percent']:g} on line {int(first['line'])}, "
                f"{other['rh_percent']:g} here)",
                line=int(other["line"]), column="date",
            )
        if rejects is not None:
            for index, r in clash.iterrows():
                line = None if pd.isna(r["line"]) else int(r["line"])
                rejects.append((shown_path(files.loc[index]), line, "date",
                                "conflicting duplicate date", f"{r['date']:%Y-%m-%d}"))
        days = days[~days["date"].isin(conflicting)]
    return days.drop_duplicates("date", keep="first").reset_index(drop=True)


_KINDS = (  # reason pattern -> its kind, where the reason holds a value of its own
    (re.compile(r"is outside the years (\S+)"), r"outside the years \1"),
    (re.compile(r"^expected \d+ (?:comma-separated )?fields"), "wrong number of fields"),
    (re.compile(r"is above the ceiling"), "above the ceiling (--max-speed-kmh)"),
    (re.compile(r"^duplicate row"), "duplicate row (the same axle)"),
    (re.compile(r"^exact repeat"), "exact repeat dropped (--drop-repeats)"),
    (re.compile(r"^ambiguous local time"), "ambiguous local time on two dates"),
    (re.compile(r"does not exist in"), "local time does not exist (clocks go forward)"),
    (re.compile(r"^a second site"), "a second site"),
)


def reason_kind(column, reason: str) -> str:
    """The kind of a reject's reason, without the row's own value, prefixed by its column:
    ``speed_kmh must be > 0`` for ``speed_kmh must be > 0, got -3.5``."""
    reason = str(reason)
    for pattern, kind in _KINDS:
        m = pattern.search(reason)
        if m:
            text = m.expand(kind)
            break
    else:
        text = re.sub(r"'[^']*'", "", reason)
        text = re.sub(r"\s*\([^)]*\)", "", text)
        text = re.split(r":|,? got\b", text)[0]
        text = " ".join(text.split())
    if column is not None and not pd.isna(column) and not text.startswith(str(column)):
        text = f"{column}: {text}"
    return text


def reason_counts(rejects: pd.DataFrame) -> dict:
    """Rejected rows counted by the kind of their reason (:func:`reason_kind`), the most
    frequent first (ties by kind)."""
    if rejects is None or not len(rejects):
        return {}
    kinds = [reason_kind(c, r) for c, r in zip(rejects["column"], rejects["reason"],
                                               strict=True)]
    counts = pd.Series(kinds).value_counts()
    order = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
    return {k: int(v) for k, v in order}
