"""Engine ``duckdb``: one streaming DuckDB query per site (and zone) over its Parquet files, and
one per (site, local day) over the files that hold several sites in a ``site`` column.

Memory is bounded by the number of (site, day) groups, not by rows. The query also computes, per
group, aggregates that show whether any row *might* be bad (:func:`_clean`, at least as strict
as the reader); a file with such a row, or one the query does not handle (time stamps not
zone-aware, complete and strictly increasing; other column types), goes through the one-site
reader (:mod:`squeal.io.engines.reader`), which decides. Local days use the zone's UTC offsets from
the same IANA database as the reader, as a search tree over the instants (:func:`zone_offsets`).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from squeal.errors import SquealError
from squeal.io import network as nw
from squeal.io import passes, tables, timestamps
from squeal.io.engines.aggregates import (
    GROUP_COLUMNS,
    FileAggregate,
    require_package,
    run_duckdb,
)
from squeal.io.engines.reader import aggregate_one

_US_PER_DAY = 86_400 * 10**6


_SHIFT_DAYS = 400_000  # makes instants back to 1678 positive before integer division


def zone_offsets(lo_ns: int, hi_ns: int, tz: str) -> tuple[np.ndarray, np.ndarray]:
    """UTC offsets [ns] of zone ``tz`` between two instants: ``starts`` (instants where the
    offset changes) and ``offsets`` (one more than ``starts``: the offset before the first
    change, then after each). Sampled every 15 min of UTC, like
    :func:`squeal.io.passes.local_day_from_instant`."""
    step = 15 * 60 * 10**9
    lo = (lo_ns // step - 1) * step
    hi = (hi_ns // step + 2) * step
    grid = np.arange(lo, hi + step, step, dtype=np.int64)
    utc = pd.DatetimeIndex(grid.astype("datetime64[ns]")).tz_localize("UTC")
    offset = utc.tz_convert(tz).tz_localize(None).asi8 - utc.tz_localize(None).asi8
    change = np.flatnonzero(np.diff(offset)) + 1
    return grid[change], np.concatenate([[offset[0]], offset[change]])


def _offset_sql(starts_us: np.ndarray, offsets_us: np.ndarray, var: str = "us") -> str:
    """A balanced CASE tree giving the offset [us] in force at instant ``var`` [us]."""
    def tree(lo: int, hi: int) -> str:  # offsets[lo..hi], starts between them
        if lo == hi:
            return str(int(offsets_us[lo]))
        mid = (lo + hi + 1) // 2
        return (f"CASE WHEN {var} < {int(starts_us[mid - 1])} THEN {tree(lo, mid - 1)} "
                f"ELSE {tree(mid, hi)} END")
    return tree(0, len(offsets_us) - 1)


_SPEED_TYPES = (pa.types.is_floating, pa.types.is_integer)


_SQUEAL_TYPES = (pa.types.is_boolean, pa.types.is_integer)


_MAX_SPAN_NS = 57 * 365 * 86_400 * 10**9  # beyond: the reader converts each (keep it exact)


def _fast_file_span(path: Path) -> tuple[str, int, int] | None:
    """(column zone, min ns, max ns) of a file the DuckDB query can aggregate, else None.

    The query takes files whose timestamp is a zone-aware Parquet timestamp without missing
    values and in strictly increasing order (then no row can repeat an earlier one, the
    reader's duplicate check; the column is read row group by row group for this, a few MB at
    a time), and whose speed and squeal columns are numbers or booleans; everything else goes
    through the one-site reader.
    """
    try:
        with pq.ParquetFile(path) as f:
            return _fast_span_of(f)
    except (KeyError, pa.ArrowException, OSError):
        return None


def _fast_span_of(f: pq.ParquetFile) -> tuple[str, int, int] | None:
    """:func:`_fast_file_span` of an open file."""
    schema = f.schema_arrow
    ts, sp, sq = (schema.field(c).type for c in passes.REQUIRED_PASS_COLUMNS)
    if not (pa.types.is_timestamp(ts) and ts.tz is not None):
        return None
    if not any(t(sp) for t in _SPEED_TYPES) or not any(t(sq) for t in _SQUEAL_TYPES):
        return None
    if f.metadata.num_rows == 0:
        return None
    unit = tables.UNIT_NS[ts.unit]
    lo, last = None, None
    try:
        for g in range(f.metadata.num_row_groups):
            col = f.read_row_group(g, columns=["timestamp"]).column(0)
            if col.null_count:
                return None
            raw = np.asarray(col.combine_chunks().cast(pa.int64()).to_numpy(), np.int64)
            if raw.size == 0:
                continue
            if (last is not None and raw[0] <= last) or np.any(raw[1:] <= raw[:-1]):
                return None
            lo = raw[0] if lo is None else lo
            last = raw[-1]
    except (pa.ArrowException, OSError):
        return None
    if lo is None:
        return None
    lo, hi = int(lo) * unit, int(last) * unit
    if hi - lo > _MAX_SPAN_NS:
        return None
    return ts.tz, lo, hi


def _fast_site_column_span(path: Path) -> tuple[str, int, int, list[str]] | None:
    """(column zone, min ns, max ns, site ids) of a file with a ``site`` column that the
    DuckDB query can aggregate, else None (the one-site reader takes it).

    As :func:`_fast_file_span`, with the time stamps strictly increasing *within each site*
    (rows of different sites may share an instant; two rows of one site at one instant go to
    the reader, whose duplicate check compares them), and every site id text without missing
    values, valid as it stands (:func:`squeal.io.network.check_site_id`, so no surrounding
    spaces). Read row group by row group: memory is bounded by a row group and the sites.
    """
    try:
        with pq.ParquetFile(path) as f:
            return _fast_site_column_span_of(f)
    except (KeyError, pa.ArrowException, OSError):
        return None


def _fast_site_column_span_of(f: pq.ParquetFile) -> tuple[str, int, int, list[str]] | None:
    """:func:`_fast_site_column_span` of an open file."""
    schema = f.schema_arrow
    ts, sp, sq = (schema.field(c).type for c in passes.REQUIRED_PASS_COLUMNS)
    site_type = schema.field("site").type
    if not (pa.types.is_timestamp(ts) and ts.tz is not None):
        return None
    if not any(t(sp) for t in _SPEED_TYPES) or not any(t(sq) for t in _SQUEAL_TYPES):
        return None
    if not (pa.types.is_string(site_type) or pa.types.is_large_string(site_type)):
        return None
    if f.metadata.num_rows == 0:
        return None
    unit = tables.UNIT_NS[ts.unit]
    last: dict[str, int] = {}
    lo = None
    for g in range(f.metadata.num_row_groups):
        group = f.read_row_group(g, columns=["timestamp", "site"])
        stamp, site = (group.column(c).combine_chunks() for c in ("timestamp", "site"))
        if stamp.null_count or site.null_count:
            return None
        if len(stamp) == 0:
            continue
        raw = np.asarray(stamp.cast(pa.int64()).to_numpy(), np.int64)
        encoded = site.dictionary_encode()
        names = encoded.dictionary.to_pylist()
        if any(nw.check_site_id(n) is not None for n in names):
            return None
        codes = np.asarray(encoded.indices.to_numpy(), np.int64)
        order = np.argsort(codes, kind="stable")
        c, t = codes[order], raw[order]
        same = c[1:] == c[:-1]
        if np.any(t[1:][same] <= t[:-1][same]):
            return None
        starts = np.flatnonzero(np.r_[True, ~same])
        ends = np.r_[starts[1:], c.size] - 1
        for a, b in zip(starts, ends, strict=True):
            name = names[c[a]]
            if name in last and t[a] <= last[name]:
                return None
            last[name] = int(t[b])
        lo = int(raw.min()) if lo is None else min(lo, int(raw.min()))
    if lo is None:
        return None
    lo, hi = lo * unit, max(last.values()) * unit
    if hi - lo > _MAX_SPAN_NS:
        return None
    return ts.tz, lo, hi, sorted(last)


def _sql_text(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


def _sql_list(paths: Sequence[Path]) -> str:
    return "[" + ", ".join(_sql_text(str(p)) for p in paths) + "]"


_CHECK_AGGREGATES = ("count(*) AS n, count(ts) AS n_ts, count(v) AS n_v, count(s) AS n_s, "
                     "min(us) AS min_us, max(us) AS max_us, min(v) AS min_v, max(v) AS max_v, "
                     "min(s) AS min_s, max(s) AS max_s")


def _clean(stats: pd.DataFrame, max_speed_kmh: float) -> np.ndarray:
    """Which rows of ``stats`` (the :data:`_CHECK_AGGREGATES` of a group of rows) hold only
    rows the reader accepts for sure: no missing value, instants a second inside the reader's
    year range, speeds finite and > 0 (DuckDB sorts NaN above +inf, so a NaN makes max_v NaN),
    squeal 0 or 1. It is at least as strict as the reader; a group it doubts goes to the
    reader, which decides."""
    ns_lo, ns_hi = tables.NS_RANGE
    n = stats["n"].to_numpy()
    with np.errstate(invalid="ignore"):
        return ((stats["n_ts"].to_numpy() == n) & (stats["n_v"].to_numpy() == n)
                & (stats["n_s"].to_numpy() == n)
                & (stats["min_us"].to_numpy(float) >= ns_lo // 1000 + 10**6)
                & (stats["max_us"].to_numpy(float) <= ns_hi // 1000 - 10**6)
                & (stats["min_v"].to_numpy(float) > 0)
                & np.isfinite(stats["max_v"].to_numpy(float))
                & (stats["max_v"].to_numpy(float) <= max_speed_kmh)
                & (stats["min_s"].to_numpy(float) >= 0) & (stats["max_s"].to_numpy(float) <= 1))


def _duckdb_site_query(con, paths: Sequence[Path], tz: str | dict, lo_ns: int, hi_ns: int,
                       by_file: bool = False) -> pd.DataFrame:
    """Per local day (or, ``by_file``, per file): count, squeal count, speed sum and M2, and
    the aggregates :func:`_clean` checks. ``tz`` a dict (site -> zone): files with a ``site``
    column, grouped per site and local day of that site's zone."""
    by_site = isinstance(tz, dict)
    inner = (f"SELECT {'site, ' if by_site else ''}timestamp AS ts, epoch_us(timestamp) AS us, "
             f"CAST(speed_kmh AS DOUBLE) AS v, CAST(squeal AS DOUBLE) AS s"
             f"{', filename' if by_file else ''} "
             f"FROM read_parquet({_sql_list(paths)}{', filename=true' if by_file else ''})")
    if by_file:
        return run_duckdb(con, f"SELECT filename, {_CHECK_AGGREGATES} FROM ({inner}) "
                          "GROUP BY filename")

    def offset(zone: str) -> str:
        starts, offsets = zone_offsets(lo_ns, hi_ns, zone)
        return _offset_sql(starts // 1000, offsets // 1000)

    if by_site:
        sites_of: dict[str, list[str]] = {}
        for site, zone in sorted(tz.items()):
            sites_of.setdefault(zone, []).append(site)
        off = "CASE " + " ".join(f"WHEN site IN ({', '.join(_sql_text(s) for s in sites)}) "
                                 f"THEN {offset(zone)}" for zone, sites in sites_of.items())
        off += " END"
    else:
        off = offset(tz)
    day = f"(us + ({off}) + {_SHIFT_DAYS * _US_PER_DAY}) // {_US_PER_DAY} - {_SHIFT_DAYS}"
    keys = "site, day" if by_site else "day"
    sql = (f"SELECT {keys}, {_CHECK_AGGREGATES}, sum(s) AS n_squeal, sum(v) AS speed_sum, "
           f"var_pop(v) * count(*) AS speed_m2 "
           f"FROM (SELECT {'site, ' if by_site else ''}{day} AS day, ts, us, v, s "
           f"FROM ({inner})) GROUP BY {keys}")
    return run_duckdb(con, sql)


def _duckdb_connection(threads: int | None = None, memory_limit: str | None = None):
    duckdb = require_package("duckdb", "duckdb")

    con = duckdb.connect(":memory:")
    if threads:
        con.execute(f"SET threads = {int(threads)}")
    if memory_limit:
        con.execute(f"SET memory_limit = '{memory_limit}'")
    con.execute("SET preserve_insertion_order = false")
    try:  # stdout may be the day table (in Jupyter, without ipywidgets, it is never shown)
        con.execute("SET enable_progress_bar = false")
    except duckdb.Error:
        pass
    return con


def aggregate_duckdb(files: Sequence[nw.PassesFile], zone_of, lenient: bool,
                      max_speed_kmh: float = passes.MAX_SPEED_KMH,
                      threads: int | None = None) -> list[FileAggregate]:
    """Aggregates of every file: one DuckDB query per (site, zone) over its clean files below
    ``site=<id>`` folders, one query per (site, local day) over the clean files with a
    ``site`` column, the one-site reader for the rest (in file order, so strict mode stops at
    the reader's first error). The connection is closed on the way out."""
    from concurrent.futures import ThreadPoolExecutor

    def span_of(f: nw.PassesFile):
        if f.site is None:
            return _fast_site_column_span(f.path)
        if f.site_column:  # below site=<id> with a site column: fast if every row says <id>
            span = _fast_site_column_span(f.path)
            return span[:3] if span is not None and span[3] == [f.site] else None
        return _fast_file_span(f.path)

    with ThreadPoolExecutor(max_workers=threads or os.cpu_count() or 1) as pool:
        spans = list(pool.map(span_of, files))
    careful: list[nw.PassesFile] = []
    fast: dict[tuple[str, str], list] = {}
    by_column: list = []  # (file, lo, hi) of clean files with a site column
    column_zones: dict[str, str] = {}  # their sites' zones
    for f, span in zip(files, spans, strict=True):
        if span is None:
            careful.append(f)
            continue
        column_tz, lo, hi, *sites = span
        try:
            zones = {s: zone_of(s) or timestamps.check_time_zone(column_tz)
                     for s in (sites[0] if sites else [f.site])}
        except SquealError:  # the reader says what is wrong with the column's zone
            careful.append(f)
            continue
        if f.site is not None:
            fast.setdefault((f.site, zones[f.site]), []).append((f, lo, hi))
        elif any(column_zones.get(s, z) != z for s, z in zones.items()):
            careful.append(f)  # a site's zone taken from two columns that disagree
        else:
            column_zones.update(zones)
            by_column.append((f, lo, hi))
    results: list[FileAggregate] = []
    with contextlib.closing(_duckdb_connection(threads)) as con:
        for (site, zone), entries in fast.items():  # files below site=<id>: zone known
            results += _query_until_clean(con, entries, zone, site, max_speed_kmh, careful)
        if by_column:
            results += _query_until_clean(con, by_column, column_zones, None, max_speed_kmh,
                                          careful)
    order = {f.path: k for k, f in enumerate(files)}
    for f in sorted(careful, key=lambda f: order[f.path]):
        results += aggregate_one(f, zone_of, lenient, max_speed_kmh=max_speed_kmh)
    return results


def _query_until_clean(con, entries: list, zone: str | dict, site: str | None,
                       max_speed_kmh: float, careful: list) -> list[FileAggregate]:
    """Aggregate ``entries`` ((file, lo, hi)) in one query; if its checks doubt a row, add the
    files holding one to ``careful`` and query the rest again. ``zone``: the zone of ``site``,
    or for files with a site column (``site`` None) each site's zone."""
    while entries:
        paths = [e[0].path for e in entries]
        lo = min(e[1] for e in entries)
        hi = max(e[2] for e in entries)
        groups = _duckdb_site_query(con, paths, zone, lo, hi)
        if _clean(groups, max_speed_kmh).all():
            name = ";".join(map(str, paths))
            keep = {"day": np.int64, "n": np.int64, "n_squeal": np.int64}
            if site is not None:
                groups = groups[list(GROUP_COLUMNS)].astype(keep)
                n = int(groups["n"].sum())
                return [FileAggregate(name, site, groups.reset_index(drop=True), n, n)]
            out = []
            for s, part in groups.groupby("site", sort=True):
                part = part[list(GROUP_COLUMNS)].astype(keep).sort_values("day")
                n = int(part["n"].sum())
                out.append(FileAggregate(name, str(s), part.reset_index(drop=True), n, n))
            return out
        per_file = _duckdb_site_query(con, paths, zone, lo, hi, by_file=True)
        suspect = set(per_file.loc[~_clean(per_file, max_speed_kmh), "filename"])
        if not suspect:  # cannot happen (the files' rows are the days' rows); be safe
            suspect = {str(e[0].path) for e in entries}
        careful += [e[0] for e in entries if str(e[0].path) in suspect]
        entries = [e for e in entries if str(e[0].path) not in suspect]
    return []
