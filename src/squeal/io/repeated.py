"""Rows of passes files that repeat another row exactly: within a file, and across files.

Within a file (:func:`repeated_rows`), a row equal in every field to an earlier row is found
cheaply: only rows with the same time, speed and squeal can be equal, so only those few are
compared in every column of the file (a file in time order costs two passes over the times,
any other a sort). What such a row means is the caller's rule (:mod:`squeal.io.passes`): two
axles of one train in one second at one speed are equal rows, so a repeat is kept, unless an
identity column shows the same axle of the same train.

Across the files of one site (:func:`copies_across_files`), a row equal in every shared field
to a row of another file is the same pass twice -- a copy under another name, overlapping
exports -- and is refused with one line naming both files and rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa

from squeal.io.tables import Check, Source, open_table

#: The reason given for a pass row that repeats an earlier row of the same axle.
DUPLICATE_REASON = "duplicate row"


@dataclass
class Repeats:
    """Rows equal in every field to an earlier row of the file (``repeat``), and the index of
    that earlier row (``first_of``; 0 elsewhere)."""

    repeat: np.ndarray
    first_of: np.ndarray


def _candidates(instant_ns: np.ndarray) -> np.ndarray:
    """Sorted indices of rows whose time equals another row's."""
    n = len(instant_ns)
    if n < 2 or np.all(instant_ns[1:] > instant_ns[:-1]):
        return np.zeros(0, dtype=np.int64)
    if np.all(instant_ns[1:] >= instant_ns[:-1]):  # in time order: equal times are adjacent
        order = np.arange(n)
    else:
        order = np.argsort(instant_ns, kind="stable")
    sorted_ns = instant_ns[order]
    same_as_next = sorted_ns[1:] == sorted_ns[:-1]
    in_group = np.zeros(n, dtype=bool)
    in_group[:-1] |= same_as_next
    in_group[1:] |= same_as_next
    return np.sort(order[in_group])


def _all_columns(source: Source) -> pa.Table:
    table = source.table
    if len(table.column_names) < len(source.columns):  # compare every column of the file
        table = open_table(source.path, (), "passes", lenient=True).table
    return table


def repeated_rows(source: Source, instant_ns: np.ndarray, speed: np.ndarray,
                  squeal: np.ndarray, identity: bool = False,
                  identity_columns=()) -> tuple[Repeats, Check]:
    """The rows equal in every field to an earlier row, and the check that makes them bad
    rows when ``identity`` (an identity column, ``identity_columns``, shows the same axle)."""
    n = len(instant_ns)
    repeat = np.zeros(n, dtype=bool)
    first_of = np.zeros(n, dtype=np.int64)
    rows = _candidates(instant_ns)
    if rows.size:
        few = pd.DataFrame({"t": instant_ns[rows], "v": speed[rows], "s": squeal[rows]})
        rows = rows[few.duplicated(keep=False).to_numpy()]
    if rows.size:
        frame = _all_columns(source).take(pa.array(rows)).to_pandas().astype(str)
        repeated = frame.duplicated(keep="first").to_numpy()
        first_row: dict = {}
        for row, k, rep in zip(rows.tolist(), frame.apply(tuple, axis=1).tolist(),
                               repeated.tolist(), strict=True):
            if not rep:
                first_row.setdefault(k, row)
            else:
                repeat[row] = True
                first_of[row] = first_row[k]
    found = Repeats(repeat, first_of)
    unit = "row" if source.kind == "parquet" else "line"
    shown = ", ".join(identity_columns)

    def reason(i: int) -> str:
        where = int(source.locations(np.array([first_of[i]]))[0])
        return (f"{DUPLICATE_REASON}: every field equals {unit} {where}, {shown} included "
                "(the same axle of the same train)")

    bad = repeat if identity else np.zeros(n, dtype=bool)
    return found, Check(None, bad, reason, lambda i: "")


def copies_across_files(sources: list[Source], keys: list[np.ndarray],
                        goods: list[np.ndarray]) -> None:
    """Refuse (one line naming both files and rows) a good row of one file equal in every
    column the two files share to a good row of an earlier file."""
    if len(sources) < 2:
        return
    key = np.concatenate([k[g] for k, g in zip(keys, goods, strict=True)])
    which = np.concatenate([np.full(int(g.sum()), f, np.int64) for f, g in enumerate(goods)])
    row = np.concatenate([np.flatnonzero(g) for g in goods])
    order = np.argsort(key, kind="stable")
    k, w, r = key[order], which[order], row[order]
    if k.size == 0:
        return
    starts = np.concatenate([[True], k[1:] != k[:-1]])
    group = np.cumsum(starts) - 1
    in_two = np.zeros(int(starts.sum()), dtype=bool)
    np.logical_or.at(in_two, group, w != w[starts][group])
    shared = in_two[group]
    if not shared.any():
        return
    cand_file, cand_row, cand_group = w[shared], r[shared], group[shared]
    tables = {f: _all_columns(sources[f]) for f in np.unique(cand_file).tolist()}

    def cells(f: int, i: int, columns) -> list[str]:
        return [str(tables[f][c][i].as_py()) for c in columns]

    found = []
    for g in np.unique(cand_group).tolist():
        here = sorted(zip(cand_file[cand_group == g].tolist(),
                          cand_row[cand_group == g].tolist(), strict=True))
        for j, (f, i) in enumerate(here):
            for f0, i0 in here[:j]:
                if f0 == f:
                    continue
                common = [c for c in tables[f].column_names if c in tables[f0].column_names]
                if cells(f, i, common) == cells(f0, i0, common):
                    found.append((f, i, f0, i0))
                    break
    if not found:
        return
    f, i, f0, i0 = min(found)
    other_at = int(sources[f0].locations(np.array([i0]))[0])
    unit = "row" if sources[f0].kind == "parquet" else "line"
    raise sources[f].error(i, None, f"equal in every field to {sources[f0].path} {unit} "
                           f"{other_at}: the same pass in two files (remove one copy)")
