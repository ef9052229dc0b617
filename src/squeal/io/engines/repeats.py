"""Rows repeated across the passes files of one site: the same passes in two files.

The one-site reader refuses a row equal in every field to an earlier row of the same file
(:func:`squeal.io.passes.validated_passes`, reason ``duplicate row``). In a network folder the
same passes can also sit in two files of one site -- a copy under another name, an export run
twice, two files cut from one log with an overlap -- and every engine would count them twice.
:func:`check_repeated_rows` looks for them, the same way for every engine, before any engine
runs:

- each file's time span comes from its Parquet footer (the ``timestamp`` column's row-group
  statistics), so files whose spans do not overlap (a site's years, say) cost nothing more;
- only where the spans of two or more files of one site overlap are their rows compared, in
  one DuckDB query restricted to the overlapping times (row groups outside them are skipped
  by their statistics), on every column the files share.

A repeated row stops the run with one line naming both files and rows (strict and lenient
alike: which copy to keep is the user's decision). Files with a ``site`` column are left to
the reader's own within-file check.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from squeal.io import network as nw
from squeal.io import tables
from squeal.io.engines.aggregates import require_package, run_duckdb

_US_PER_DAY = 86_400 * 10**6


def _span_us(path: Path) -> tuple[float, float] | None:
    """(first, last) time of the file's ``timestamp`` column [us since 1970, UTC for a zoned
    column, wall clock for a naive one, widened by a day] from its footer; None when the
    footer cannot tell (text time stamps, no statistics): then the span is unknown."""
    try:
        with pq.ParquetFile(path) as f:
            field = f.schema_arrow.field("timestamp")
            if not pa.types.is_timestamp(field.type):
                return None
            scale = tables.UNIT_NS[field.type.unit] / 1000
            margin = 0 if field.type.tz is not None else _US_PER_DAY
            lo = hi = None
            meta = f.metadata
            for g in range(meta.num_row_groups):
                group = meta.row_group(g)
                if group.num_rows == 0:
                    continue
                col = next(group.column(j) for j in range(group.num_columns)
                           if group.column(j).path_in_schema == "timestamp")
                stats = col.statistics
                if stats is None or not stats.has_min_max:
                    return None
                a, b = stats.min_raw * scale, stats.max_raw * scale
                lo = a if lo is None else min(lo, a)
                hi = b if hi is None else max(hi, b)
            return None if lo is None else (lo - margin, hi + margin)
    except (KeyError, StopIteration, pa.ArrowException, OSError):
        return None  # the reader says what is wrong with the file


def _shared_times(spans: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The times covered by two or more of ``spans`` (closed intervals), as intervals."""
    events = sorted([(lo, 0) for lo, _ in spans] + [(hi, 1) for _, hi in spans])
    out, depth, start = [], 0, None
    for t, end in events:  # at equal times starts (0) come before ends (1): closed intervals
        depth += -1 if end else 1
        if depth >= 2 and start is None:
            start = t
        elif depth < 2 and start is not None:
            out.append((start, t))
            start = None
    return out


def check_repeated_rows(files: Sequence[nw.PassesFile]) -> None:
    """Refuse (:class:`squeal.io.tables.RowError`, one line) a row of a passes file below a
    ``site=<id>`` folder equal in every shared column to a row of another file of that site."""
    by_site: dict[str, list[nw.PassesFile]] = {}
    for f in files:
        if f.site is not None and not f.site_column:
            by_site.setdefault(f.site, []).append(f)
    for site_files in by_site.values():
        if len(site_files) < 2:
            continue
        spans = {f.path: _span_us(f.path) for f in site_files}
        known = [(s, f) for f in site_files if (s := spans[f.path]) is not None]
        unknown = [f for f in site_files if spans[f.path] is None]
        if unknown:  # a span the footer cannot tell: compare those files with all others
            overlapping, windows = site_files, None
        else:
            windows = _shared_times([s for s, _ in known])
            if not windows:
                continue
            overlapping = [f for s, f in known
                           if any(s[0] <= b and a <= s[1] for a, b in windows)]
        _compare(overlapping, windows)


def _compare(files: list[nw.PassesFile], windows) -> None:
    duckdb = require_package("duckdb", "duckdb")
    try:
        names = [set(pq.read_schema(f.path).names) for f in files]
    except (pa.ArrowException, OSError):
        return  # the reader says what is wrong with the file
    shared = sorted(set.intersection(*names), key=lambda c: (c != "timestamp", c))
    cols = ", ".join('"' + c.replace('"', '""') + '"' for c in shared)
    paths = "[" + ", ".join("'" + str(f.path).replace("'", "''") + "'" for f in files) + "]"
    where = "" if windows is None else "WHERE " + " OR ".join(
        f"(epoch_us(\"timestamp\") BETWEEN {int(a) - 1} AND {int(b) + 1})" for a, b in windows)
    order = {str(f.path): k for k, f in enumerate(files)}
    sql = (f"SELECT list(filename ORDER BY filename, file_row_number) AS f, "
           f"list(file_row_number ORDER BY filename, file_row_number) AS r "
           f"FROM read_parquet({paths}, filename=true, file_row_number=true, "
           f"union_by_name=true) {where} GROUP BY {cols} "
           f"HAVING count(DISTINCT filename) > 1")
    con = duckdb.connect(":memory:")
    try:
        con.execute("SET enable_progress_bar = false")
        rows = run_duckdb(con, sql, fetch="rows")
    except duckdb.Error:
        return  # a file DuckDB cannot read: the reader says what is wrong with it
    finally:
        con.close()
    if not rows:
        return
    found = []
    for in_files, at_rows in rows:
        pairs = sorted(zip(in_files, at_rows, strict=True), key=lambda p: (order[p[0]], p[1]))
        first = pairs[0]
        second = next(p for p in pairs if p[0] != first[0])
        found.append((order[second[0]], second[1], second, first))
    _, _, (file2, row2), (file1, row1) = min(found)
    raise tables.RowError(file2, f"equal in every field to {file1} row {row1 + 1}: the same "
                          "pass in two files of one site (remove one copy)", line=row2 + 1)
