"""Humidity readings to daily means: one tolerance and one rule for every weather reader.

- **Tolerance.** Relative humidity lies in 0-100 %. A reading up to
  :data:`RH_TOLERANCE_PERCENT` above 100 % (a capacitive sensor near saturation, fog) is read as
  100 % and counted; a larger one, or a negative one, is a bad row. The same for every reader
  (plain daily and sub-daily tables, the BoM files). That tolerance is an assumption: we could
  not check what the Bureau of Meteorology's own notes say about such values.
- **Repeated observations** (:func:`sub_daily_means`). Two sub-daily readings at one instant
  with the same value are one reading given twice: merged and counted. Two different values at
  one instant cannot both be right: refused, or with ``lenient`` both rejected (the day keeps
  its other readings) -- as the daily layout treats a date given twice
  (:func:`squeal.io.tables.check_daily_duplicates`).
- **Enough readings** (:func:`sub_daily_means`). A day's mean of sub-daily readings is used
  only when it has at least ``min_readings`` readings (:data:`squeal.io.inputs.DEFAULT_MIN_READINGS`
  by default) and, from 4 on, at least one in each quarter of the local day (00-06, 06-12,
  12-18, 18-24 h). Relative humidity follows a daily cycle (highest near dawn, lowest in the
  afternoon), so a mean of part of the day is biased: three afternoon readings give a mean
  well below the day's. A day that fails is a day without weather, counted and listed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from squeal.errors import InputError
from squeal.io.tables import EPOCH, Check, empty_rejects, shown_path

#: Readings up to this much above 100 % are read as 100 % (an assumption: sensor tolerance near
#: saturation); larger is an error.
RH_TOLERANCE_PERCENT = 2.0
#: Hours of the local day in each quarter a day's readings must cover.
QUARTER_HOURS = 6


@dataclass
class DailyHumidity:
    """Daily mean relative humidity read from weather files.

    Attributes
    ----------
    days : pandas.DataFrame
        Columns ``date`` (datetime64[ns], local calendar day) and ``rh_percent`` (float, [%]),
        one row per day that has a mean; days without one are absent. Sub-daily weather also
        has ``n_readings``, the readings each day's mean is of.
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
        means are made of (:func:`squeal.io.bom.read_bom_half_hourly`). None otherwise.
    notes : tuple of str
        Lines for the account.
    n_repeats_merged : int
        Sub-daily readings that repeat another reading of the same instant exactly (merged).
    n_clipped : int
        Readings above 100 % (up to the tolerance) read as 100 %.
    n_days_too_few : int
        Days whose sub-daily readings were too few, or not spread over the day, for a mean.
    readings : Readings or None
        Sub-daily weather: the readings the means are of (repeats within the file resolved),
        so that the readings of several files are averaged per day together
        (:func:`squeal.io.weather.read_weather`). None for daily layouts.
    """

    days: pd.DataFrame
    source_format: str
    n_rows_read: int = 0
    n_rows_unused: int = 0
    rejects: pd.DataFrame = field(default_factory=lambda: empty_rejects())
    observations: pd.DataFrame | None = None
    notes: tuple[str, ...] = ()
    n_repeats_merged: int = 0
    n_clipped: int = 0
    n_days_too_few: int = 0
    readings: Readings | None = None


def rh_checks(values: np.ndarray, column: str, shown) -> tuple[np.ndarray, np.ndarray, Check]:
    """Readings [%] clipped to 100 where just above it, the mask of those clipped, and the
    check of the rest (NaN = no reading, not checked). ``-0`` is read as 0."""
    with np.errstate(invalid="ignore"):
        bad = (values < 0) | (values > 100 + RH_TOLERANCE_PERCENT)
        clipped = (values > 100) & ~bad
    out = np.where(clipped, 100.0, values) + 0.0  # + 0.0: no -0 in any table
    return out, clipped, Check(column, bad, lambda i: (
        f"relative humidity must be within 0-100 % (up to {100 + RH_TOLERANCE_PERCENT:g} % "
        f"read as 100 %), got {shown(i)}"), shown)


@dataclass
class Readings:
    """Kept sub-daily readings of one file (or of several, :meth:`concat`), for
    :func:`sub_daily_means`: per reading its local ``day`` (days since 1970), an ``instant``
    key (equal for equal times), the local clock ``hour`` of its day [h], ``rh`` [%], the
    ``line`` it came from, and the text of its time (``when``) for messages. ``comparable``
    marks readings whose instant is certain (False for a local time that happens twice, which
    may be two instants); ``path``, the file of each reading (None: the one file given to
    :func:`sub_daily_means`)."""

    day: np.ndarray
    instant: np.ndarray
    hour: np.ndarray
    rh: np.ndarray
    line: np.ndarray
    when: list
    comparable: np.ndarray | None = None
    path: np.ndarray | None = None

    def subset(self, keep: np.ndarray) -> Readings:
        """The readings where ``keep`` holds."""
        rows = np.flatnonzero(keep)
        return Readings(day=self.day[rows], instant=self.instant[rows], hour=self.hour[rows],
                        rh=self.rh[rows], line=self.line[rows],
                        when=[self.when[i] for i in rows.tolist()],
                        comparable=None if self.comparable is None else self.comparable[rows],
                        path=None if self.path is None else self.path[rows])

    @staticmethod
    def concat(parts) -> Readings:
        """The readings of several files, ``(path, Readings)`` pairs, one after the other,
        each reading labelled with its file."""
        n = [r.rh.size for _, r in parts]
        return Readings(
            day=np.concatenate([r.day for _, r in parts]),
            instant=np.concatenate([r.instant for _, r in parts]),
            hour=np.concatenate([r.hour for _, r in parts]),
            rh=np.concatenate([r.rh for _, r in parts]),
            line=np.concatenate([r.line for _, r in parts]),
            when=[w for _, r in parts for w in r.when],
            comparable=np.concatenate([np.ones(r.rh.size, dtype=bool) if r.comparable is None
                                       else r.comparable for _, r in parts]),
            path=np.array([p for (p, _), k in zip(parts, n, strict=True) for _ in range(k)],
                          dtype=object))


def sub_daily_means(path, readings: Readings, lenient: bool, min_readings: int,
                    rejects: list, column: str = "rh_percent"):
    """Daily means of sub-daily readings by the rules of the module doc.

    Returns ``(days, n_merged, too_few, kept)``: ``days`` with ``date``, ``rh_percent`` and
    ``n_readings``; the count of readings merged as exact repeats; the dates (datetime64)
    whose readings were too few or not spread over the day; the readings the means are of. A
    conflict raises :class:`~squeal.errors.InputError` naming both lines, or with ``lenient``
    is appended to ``rejects``.
    """
    r, n_merged = resolve_repeats(path, readings, lenient, rejects, column)
    days, too_few = daily_means(r, min_readings)
    return days, n_merged, too_few, r


def resolve_repeats(path, readings: Readings, lenient: bool, rejects: list,
                    column: str = "rh_percent") -> tuple[Readings, int]:
    """The readings left when exact repeats at one instant are merged and conflicting ones
    refused (or, with ``lenient``, appended to ``rejects``), and the count merged (module
    doc)."""
    r = readings
    n = r.rh.size

    def file_of(i: int):
        return path if r.path is None else r.path[i]

    comparable = np.ones(n, dtype=bool) if r.comparable is None else r.comparable
    keep = np.ones(n, dtype=bool)
    n_merged = 0
    if n > 1:
        frame = pd.DataFrame({"t": r.instant, "rh": r.rh, "i": np.arange(n)})[comparable]
        shared = frame[frame["t"].duplicated(keep=False)]
        if len(shared):
            spread = shared.groupby("t")["rh"].agg(lambda s: s.max() - s.min())
            clash = set(spread.index[spread.to_numpy() > 1e-9].tolist())
            repeats = shared[~shared["t"].isin(clash)]
            merged = repeats["i"][repeats["t"].duplicated(keep="first")].to_numpy()
            keep[merged] = False
            n_merged = int(merged.size)
            if clash:
                bad = shared[shared["t"].isin(clash)].sort_values("i")
                if not lenient:
                    first = bad.iloc[0]
                    other = bad[bad["t"] == first["t"]].iloc[1]
                    i, j = int(first["i"]), int(other["i"])
                    where = (f"line {int(r.line[i])}" if file_of(i) == file_of(j) else
                             f"{shown_path(file_of(i))} line {int(r.line[i])}")
                    raise InputError(file_of(j), (
                        f"two readings at {r.when[j]} with different {column} "
                        f"({r.rh[i]:g} on {where}, {r.rh[j]:g} here)"),
                        line=int(r.line[j]), column=column)
                for i in bad["i"].tolist():
                    rejects.append((shown_path(file_of(i)), int(r.line[i]), column,
                                    "conflicting readings at one instant", str(r.when[i])))
                keep[bad["i"].to_numpy()] = False
    return (r if keep.all() else r.subset(keep)), n_merged


def daily_means(r: Readings, min_readings: int):
    """``(days, too_few)`` of :func:`sub_daily_means`: the mean of each local day that has
    enough readings (module doc), and the dates of those that have not."""
    day, rh, hour = r.day, r.rh, r.hour
    if day.size == 0:
        return (pd.DataFrame({"date": pd.Series(dtype="datetime64[ns]"),
                              "rh_percent": pd.Series(dtype=float),
                              "n_readings": pd.Series(dtype=np.int64)}),
                np.zeros(0, dtype="datetime64[ns]"))
    quarter = np.clip(np.floor_divide(hour, QUARTER_HOURS), 0, 3).astype(np.int64)
    frame = pd.DataFrame({"day": day, "rh": rh, "q": quarter})
    per_day = frame.groupby("day", sort=True).agg(rh_percent=("rh", "mean"),
                                                  n_readings=("rh", "size"),
                                                  quarters=("q", "nunique"))
    enough = per_day["n_readings"].to_numpy() >= min_readings
    if min_readings >= 4:
        enough &= per_day["quarters"].to_numpy() == 4
    dates = (EPOCH + per_day.index.to_numpy()).astype("datetime64[ns]")
    days = pd.DataFrame({"date": dates[enough],
                         "rh_percent": per_day["rh_percent"].to_numpy()[enough] + 0.0,
                         "n_readings": per_day["n_readings"].to_numpy(np.int64)[enough]})
    return days, dates[~enough]


def too_few_note(dates: np.ndarray, min_readings: int) -> str:
    """The account's line for days whose sub-daily readings were too few for a mean."""
    shown = ", ".join(f"{pd.Timestamp(d):%Y-%m-%d}" for d in dates[:5])
    more = " ..." if dates.size > 5 else ""
    rule = (f"fewer than {min_readings} readings, or none in one of the quarters 00-06, "
            "06-12, 12-18, 18-24 h" if min_readings >= 4 else
            f"fewer than {min_readings} readings")
    return f"{dates.size:,d} {TOO_FEW_MARK} ({rule}; --min-readings): {shown}{more}"


#: The words of every :func:`too_few_note` line after its count.
TOO_FEW_MARK = "days of sub-daily weather without a daily mean"
