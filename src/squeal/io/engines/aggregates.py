"""Partial aggregates of passes per local day, and how they combine exactly.

Every engine reduces a file (or a query's share of files) to per-day groups -- count n, squeal
count, speed sum S and the sum of squared deviations from the group mean M2 -- which combine
exactly by Chan et al.'s pairwise update, so day means and the used passes' speed moments
(kappa, eq 15) agree between engines to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from squeal.errors import SquealError

GROUP_COLUMNS = ("day", "n", "n_squeal", "speed_sum", "speed_m2")


def empty_groups() -> pd.DataFrame:
    return pd.DataFrame({"day": pd.Series(dtype=np.int64), "n": pd.Series(dtype=np.int64),
                         "n_squeal": pd.Series(dtype=np.int64),
                         "speed_sum": pd.Series(dtype=float),
                         "speed_m2": pd.Series(dtype=float)})


def groups_of_passes(day: np.ndarray, squeal: np.ndarray, speed_kmh: np.ndarray
                     ) -> pd.DataFrame:
    """Per local day: n, squeal count, speed sum and sum of squared deviations from the day's
    mean speed, by :func:`numpy.bincount` (days since 1970-01-01)."""
    if day.size == 0:
        return empty_groups()
    first = int(day.min())
    index = day - first
    n = np.bincount(index)
    present = np.flatnonzero(n)
    s1 = np.bincount(index, weights=speed_kmh)
    mean = np.divide(s1, n, out=np.zeros_like(s1), where=n > 0)
    m2 = np.bincount(index, weights=(speed_kmh - mean[index]) ** 2)
    n_sq = np.bincount(index, weights=squeal.astype(np.float64))
    return pd.DataFrame({"day": (present + first).astype(np.int64),
                         "n": n[present].astype(np.int64),
                         "n_squeal": np.rint(n_sq[present]).astype(np.int64),
                         "speed_sum": s1[present], "speed_m2": m2[present]})


def combine_groups(parts: Sequence[pd.DataFrame], by: Sequence[str] = ("day",)) -> pd.DataFrame:
    """Merge partial aggregates with equal keys: n, squeal and S add up; M2 by Chan's update
    M2 = sum M2_i + sum n_i (mean_i - mean)^2."""
    parts = [p for p in parts if len(p)]
    if not parts:
        return empty_groups()
    frame = pd.concat(parts, ignore_index=True)
    by = list(by)
    if not frame.duplicated(by).any():
        return frame.sort_values(by).reset_index(drop=True)
    sums = frame.groupby(by, sort=True)[["n", "n_squeal", "speed_sum"]].sum()
    mean = (sums["speed_sum"] / sums["n"]).rename("_mean")
    frame = frame.join(mean, on=by)
    frame["_dev"] = frame["speed_m2"] + frame["n"] * (
        frame["speed_sum"] / frame["n"] - frame["_mean"]) ** 2
    sums["speed_m2"] = frame.groupby(by, sort=True)["_dev"].sum()
    return sums.reset_index()


def speed_moments(groups: pd.DataFrame) -> tuple[float, float]:
    """Mean and sd (ddof = 1) of all passes in ``groups`` [km/h]."""
    n = int(groups["n"].sum())
    if n == 0:
        return float("nan"), float("nan")
    mean = float(groups["speed_sum"].sum()) / n
    m2 = float((groups["speed_m2"] + groups["n"] * (groups["speed_sum"] / groups["n"]
                                                    - mean) ** 2).sum())
    return mean, (math.sqrt(m2 / (n - 1)) if n > 1 else float("nan"))


@dataclass
class FileAggregate:
    """What one passes file contributes: its site, groups, rows read and rejected rows."""

    path: str
    site: str
    groups: pd.DataFrame
    n_read: int
    n_good: int
    rejects: list = field(default_factory=list)
    error: SquealError | None = None


def run_duckdb(con, sql: str, fetch: str = "df"):
    """Run a DuckDB query and fetch its result (``df``: a DataFrame, ``rows``: tuples). DuckDB
    runs Python's signal handlers while it works and turns the
    :class:`~squeal.io.safeio.Interrupted`
    of a SIGINT or SIGTERM into its own error ("Query interrupted"): the run then ends as
    interrupted, not with a traceback."""
    from squeal.io import safeio

    try:
        result = con.execute(sql)
        return result.df() if fetch == "df" else result.fetchall()
    except Exception:
        safeio.reraise_signal()
        raise


def require_package(module: str, engine: str, package: str | None = None):
    """Import ``module`` for engine ``engine``; a missing package is one line (a
    :class:`SquealError`, exit 2) naming the engine and the package, not a traceback."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        package = package or module
        raise SquealError(f"engine {engine} (--engine) needs the Python package {package!r}, "
                          f"which is not installed (pip install {package}, or use --engine "
                          "pandas)") from None
