"""Engine ``pandas``: each passes file through the one-site reader, aggregated per local day.

The same path serves Dask (one task per file) and DuckDB's careful path (files whose rows its
checks doubt), so validation, reasons, strict-mode errors and rejected rows are the reader's
own (:func:`squeal.io.passes.validated_passes`); files holding several sites in a ``site`` column
are checked row by row, each site's time stamps in its own zone.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from squeal.errors import InputError, SquealError
from squeal.io import network as nw
from squeal.io import passes, repeated, tables, timestamps
from squeal.io.engines.aggregates import FileAggregate, empty_groups, groups_of_passes


def aggregate_file(path, site: str, tz: str | None, lenient: bool,
                   keep_error: bool = False,
                   max_speed_kmh: float = passes.MAX_SPEED_KMH) -> FileAggregate:
    """Validate one passes file with the one-site reader and aggregate it per local day.

    With ``keep_error`` a :class:`SquealError` is returned in ``error`` instead of raised (a
    cluster worker hands it back to the client, which raises the first in file order).
    """
    try:
        good = passes.validated_passes(path, tz, lenient, max_speed_kmh=max_speed_kmh)
    except SquealError as err:
        if not keep_error:
            raise
        return FileAggregate(str(path), site, empty_groups(), 0, 0,
                             error=SquealError(str(err)))
    groups = groups_of_passes(good.day, good.squeal, good.speed_kmh)
    return FileAggregate(str(path), site, groups, int(good.n_read),
                         int(good.good.sum()), list(good.rejects))


def aggregate_file_by_site_column(path, zone_of, lenient: bool, keep_error: bool = False,
                                  max_speed_kmh: float = passes.MAX_SPEED_KMH,
                                  folder_site: str | None = None) -> list[FileAggregate]:
    """A passes file holding several sites in a ``site`` column: every row checked as the
    one-site reader checks it, plus its site id (which must be ``folder_site`` when the file
    sits below a ``site=<id>`` folder); each site's timestamps read in its own zone. One
    aggregate per site; rows whose site id is bad are counted under site ``""``."""
    try:
        source = tables.open_table(path, (*passes.REQUIRED_PASS_COLUMNS, "site"), "passes",
                                   lenient,
                                   parquet_columns=(*passes.REQUIRED_PASS_COLUMNS, "site"))
        table = source.table
        n = table.num_rows
        try:
            site, checks = site_checks(tables.as_array(table["site"]), folder_site)
            site_ok = ~np.logical_or.reduce([c.bad for c in checks])
            site_text = np.where(site_ok, site.astype(str), "")
            day = np.zeros(n, dtype=np.int64)
            instant_ns = np.zeros(n, dtype=np.int64)
            stamps = tables.as_array(table["timestamp"])
            for s in sorted(set(site_text[site_ok].tolist())):
                rows = np.flatnonzero(site_text == s)
                instants: dict = {}
                sub_day, sub_checks = timestamps.timestamp_column(
                    stamps.take(pa.array(rows)), timestamps.check_time_zone(zone_of(s)),
                    instants=instants)
                day[rows] = sub_day
                instant_ns[rows] = instants["ns"]
                checks += [scatter_by_site(c, rows, n) for c in sub_checks]
            speed, speed_checks = tables.numeric_column(
                tables.as_array(table["speed_kmh"]), "speed_kmh", positive=True,
                allow_missing=False, maximum=max_speed_kmh, maximum_option="--max-speed-kmh")
            squeal, squeal_checks = passes.squeal_column(tables.as_array(table["squeal"]))
        except tables.ColumnError as err:
            raise InputError(source.path, err.message, column=err.column) from None
        _, duplicate = repeated.repeated_rows(source, instant_ns, speed, squeal,
                                              identity="axle_id" in source.columns,
                                              identity_columns=["axle_id"])
        good = tables.apply_checks(source, checks + speed_checks + squeal_checks + [duplicate],
                                   lenient)
    except SquealError as err:
        if not keep_error:
            raise
        return [FileAggregate(str(path), "", empty_groups(), 0, 0, error=SquealError(str(err)))]
    out = []
    rows_of_bad_site = int((~site_ok).sum())
    for s in sorted(set(site_text[site_ok].tolist())):
        mine = site_text == s
        use = mine & good
        out.append(FileAggregate(str(path), s, groups_of_passes(day[use], squeal[use],
                                                                speed[use]),
                                 int(mine.sum()), int(use.sum()),
                                 [r for r, m in zip(source.rejects, _reject_sites(
                                     source, site_text), strict=True) if m == s]))
    if rows_of_bad_site or len(source.skipped_lines):
        out.append(FileAggregate(str(path), "", empty_groups(),
                                 rows_of_bad_site + len(source.skipped_lines), 0,
                                 [r for r, m in zip(source.rejects, _reject_sites(
                                     source, site_text), strict=True) if m == ""]))
    return out


def _reject_sites(source, site_text: np.ndarray) -> list[str]:
    """The site of each rejected row of ``source`` (``""``: its site id is bad, or the row
    could not be split into fields)."""
    if not source.rejects:
        return []
    n = len(site_text)
    location = source.locations(np.arange(n))
    where = {int(loc): i for i, loc in enumerate(location.tolist())}
    return [site_text[where[r[1]]] if r[1] in where else "" for r in source.rejects]


def aggregate_one(f: nw.PassesFile, zone_of, lenient: bool, keep_error: bool = False,
                   max_speed_kmh: float = passes.MAX_SPEED_KMH) -> list[FileAggregate]:
    """One file through the one-site reader: its site from its folder, or from its ``site``
    column (``f.site`` None; with both, each row's must be the folder's). A Parquet file
    with the passes columns and no row (an empty partition, as Spark or Dask may write one)
    holds no pass: nothing is read from it."""
    if _empty_parquet(f.path):
        return []
    if f.site is None or f.site_column:
        return aggregate_file_by_site_column(f.path, zone_of, lenient, keep_error,
                                             max_speed_kmh, folder_site=f.site)
    return [aggregate_file(f.path, f.site, zone_of(f.site), lenient, keep_error,
                           max_speed_kmh)]


def _empty_parquet(path) -> bool:
    """A Parquet file with every required passes column and no row."""
    try:
        with pq.ParquetFile(path) as f:
            return f.metadata.num_rows == 0 and all(
                c in f.schema_arrow.names for c in passes.REQUIRED_PASS_COLUMNS)
    except (pa.ArrowException, OSError):
        return False


def site_checks(arr: pa.Array, folder_site: str | None = None):
    """Site id of each row and the checks of the ``site`` column (with ``folder_site``: a
    valid id must be that site, the one its ``site=<id>`` folder names)."""
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        raise tables.ColumnTypeError("site", arr.type, "text (site ids)")
    text, missing = tables.trimmed_text(arr)
    values = np.asarray(text.to_numpy(zero_copy_only=False), dtype=object)
    invalid = np.array([not missing[i] and nw.check_site_id(v) is not None
                        for i, v in enumerate(values)], dtype=bool)
    shown = tables.text_at(arr)
    checks = [
        tables.Check("site", missing, lambda i: "site is missing", shown),
        tables.Check("site", invalid, lambda i: str(nw.check_site_id(str(values[i]))), shown),
    ]
    if folder_site is not None:
        other = ~missing & ~invalid & (values != folder_site)
        checks.append(tables.Check("site", other, lambda i: (
            f"site {values[i]!r} differs from its folder site={folder_site}"), shown))
    return values, checks


def scatter_by_site(check: tables.Check, rows: np.ndarray, n: int) -> tables.Check:
    """A check computed on ``rows`` of a table, as a check of the whole table."""
    bad = np.zeros(n, dtype=bool)
    bad[rows] = check.bad
    where = np.full(n, -1, dtype=np.int64)
    where[rows] = np.arange(rows.size)
    return tables.Check(check.column, bad, lambda i: check.reason(int(where[i])),
                     lambda i: check.value(int(where[i])))
