"""The per-day table: passes, squeal events and mean humidity per local calendar day.

The paper compares its model with daily counts: for each day, how many axle passes the wayside
system saw, how many of them squealed (level above 90 dB), and the day's mean relative humidity.
:func:`load_days` turns a user's own files (read by :mod:`squeal.io.passes` and
:mod:`squeal.io.weather`) into that table, with an account of every row:

    n_passes_read = n_passes_used + n_passes_rejected + n_passes_without_weather

Errors: by default the first malformed row stops everything with one line naming the file, the
line (for Parquet: the row, first row = 1), the column and what is wrong; the CLI turns it into
exit status 2. With ``lenient=True`` bad rows are set aside with their reasons (see
:func:`write_rejects`) and the rest is used.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from squeal.errors import SquealError
from squeal.io import manifest, safeio
from squeal.io.inputs import ReadOptions, expand_paths
from squeal.io.passes import MAX_SPEED_KMH, FirstSite, validated_passes
from squeal.io.tables import EPOCH, empty_rejects, reason_counts, shown_path
from squeal.io.timestamps import check_time_zone
from squeal.io.weather import read_weather
from squeal.results import Field, Reported, Summary, field_table, field_values

DAY_COLUMNS = ("date", "n_passes", "n_squeal", "rh_percent", "mean_speed_kmh")


@dataclass
class DayTable(Reported):
    """The per-day table with the account of every pass read (``str()``, ``_repr_html_`` and
    ``to_json()`` from :class:`squeal.results.Reported`).

    Attributes
    ----------
    days : pandas.DataFrame
        One row per local calendar day that has passes *and* weather: ``date``
        (datetime64[ns]), ``n_passes`` (int), ``n_squeal`` (int), ``rh_percent`` (float, [%]),
        ``mean_speed_kmh`` (float, [km/h]).
    mean_speed_kmh, sd_speed_kmh : float
        Mean and standard deviation (ddof = 1) of speed over the used passes [km/h].
    n_passes_read : int
        Data rows of the passes file.
    n_passes_used : int
        Valid passes on days with weather (the sum of ``days.n_passes``).
    n_passes_rejected : int
        Rows rejected by validation (lenient mode; 0 in strict mode).
    n_passes_duplicate : int
        Of those, rows equal in every field to an earlier row of the same axle (an
        ``axle_id`` column; their own reason).
    n_passes_repeated : int
        Valid rows equal in every field to an earlier row of their file, kept (two axles of
        one train in one second at one speed).
    n_passes_repeats_dropped : int
        Rows equal in every field to an earlier row, dropped on request (``--drop-repeats``;
        counted among the rejected).
    n_passes_dst_resolved : int
        Valid passes at a local time that happens twice (clocks go back) on one local date,
        counted on that date.
    passes_files : dict
        Rows read from each passes file, in the order read.
    n_passes_without_weather : int
        Valid passes on days that have no weather.
    n_days_without_weather : int
        Days with valid passes but no weather.
    days_without_weather : pandas.DataFrame
        Those days: ``date`` and ``n_passes``.
    n_weather_days : int
        Days with a daily mean RH in the weather input.
    weather_format : str
        The detected weather format(s).
    rejects : pandas.DataFrame
        Rejected rows of passes and weather: ``file``, ``line``, ``column``, ``reason``, ``value``.
    n_weather_rows_read : int
        Data rows of the weather file(s).
    n_weather_rows_unused : int
        Weather rows read but without a usable reading (empty; BoM: a missing 9 am or 3 pm
        reading, or a W/S/I quality flag).
    n_weather_rows_rejected : int
        Weather rows rejected (lenient; a date several files disagree about: one per file).
    tz : str or None
        The time zone that defined the local days (None: the date written in each timestamp).
    weather_notes : tuple of str
        The weather reader's lines for the account (e.g. the rail-temperature assumption).
    n_weather_repeats_merged : int
        Sub-daily readings repeating another reading of the same instant exactly, merged.
    n_weather_clipped : int
        Readings above 100 % (up to the tolerance) read as 100 %.
    n_weather_days_too_few : int
        Days with sub-daily readings too few, or not spread over the day, for a daily mean.
    """

    days: pd.DataFrame
    mean_speed_kmh: float
    sd_speed_kmh: float
    n_passes_read: int
    n_passes_used: int
    n_passes_rejected: int
    n_passes_without_weather: int
    n_days_without_weather: int
    days_without_weather: pd.DataFrame
    n_weather_days: int
    weather_format: str
    rejects: pd.DataFrame
    n_passes_duplicate: int = 0
    n_weather_rows_read: int = 0
    n_weather_rows_unused: int = 0
    n_weather_rows_rejected: int = 0
    tz: str | None = None
    weather_notes: tuple[str, ...] = ()
    n_passes_repeated: int = 0
    n_passes_repeats_dropped: int = 0
    n_passes_dst_resolved: int = 0
    passes_files: dict = field(default_factory=dict)
    n_weather_repeats_merged: int = 0
    n_weather_clipped: int = 0
    n_weather_days_too_few: int = 0

    @property
    def rejected_by_reason(self) -> dict:
        """Rejected rows (passes and weather) counted by reason, the most frequent first
        (:func:`squeal.io.tables.reason_counts`)."""
        return reason_counts(self.rejects)

    def accounting_holds(self) -> bool:
        """True when read = used + rejected + without weather."""
        return self.n_passes_read == (self.n_passes_used + self.n_passes_rejected
                                      + self.n_passes_without_weather)

    def as_dict(self) -> dict:
        """The account of the rows and the speed statistics (:data:`DAY_TABLE_FIELDS`), plain
        values (None where undefined), then the rows read per passes file and the rejected
        rows by reason (:data:`DAY_TABLE_PARTS`)."""
        return {**field_values(self, DAY_TABLE_FIELDS),
                "passes_files": dict(self.passes_files),
                "rejected_by_reason": self.rejected_by_reason}

    def summary(self) -> Summary:
        """The account of every row read and the speed statistics, for a person
        (:class:`squeal.results.Summary`: text, HTML, ``to_frame()``)."""
        notes = list(self.weather_notes)
        if len(self.passes_files) > 1:
            shown = "; ".join(f"{k}: {v:,d}" for k, v in list(self.passes_files.items())[:12])
            more = f"; {len(self.passes_files) - 12} more files" if len(
                self.passes_files) > 12 else ""
            notes.append(f"passes read per file, in order: {shown}{more}")
        reasons = self.rejected_by_reason
        if reasons:
            top = list(reasons.items())
            shown = "; ".join(f"{k}: {v:,d}" for k, v in top[:5])
            more = f"; {len(top) - 5} more reasons" if len(top) > 5 else ""
            notes.append(f"rejected by reason: {shown}{more}")
        if self.n_passes_repeated:
            notes.append(f"{self.n_passes_repeated:,d} rows repeat an earlier row exactly: kept "
                         "(two axles of one train in one second at one speed look alike; "
                         "--drop-repeats drops them)")
        if self.n_passes_dst_resolved:
            notes.append(f"{self.n_passes_dst_resolved:,d} passes at a local time that happens "
                         "twice (clocks go back) counted on their date, the same for both")
        if self.n_days_without_weather:
            shown = ", ".join(f"{d:%Y-%m-%d}" for d in self.days_without_weather["date"][:5])
            more = " ..." if self.n_days_without_weather > 5 else ""
            notes.append(f"days without weather: {shown}{more}")
        notes.append("passes read = used + rejected + on days without weather"
                     + ("" if self.accounting_holds() else " DOES NOT HOLD"))
        return Summary("Per-day table", [field_table(self, DAY_TABLE_FIELDS)], notes)


#: What a per-day table reports (``squeal days``; with a fit, ``squeal fit`` and its JSON).
DAY_TABLE_FIELDS = (
    Field("n_passes_read", "passes read", ",d"),
    Field("n_passes_used", "  used", ",d"),
    Field("n_days_used", "    on days with passes and weather", ",d",
          get=lambda t: len(t.days)),
    Field("n_passes_rejected", "  rejected", ",d"),
    Field("n_passes_duplicate", "    of them duplicate rows", ",d"),
    Field("n_passes_repeats_dropped", "    of them exact repeats dropped", ",d"),
    Field("n_passes_repeated", "  exact repeats kept (in used and without weather)", ",d"),
    Field("n_passes_dst_resolved", "  repeated-hour local times on their date", ",d"),
    Field("n_passes_without_weather", "  on days without weather", ",d"),
    Field("n_days_without_weather", "    days without weather", ",d"),
    Field("weather_format", "weather format"),
    Field("n_weather_rows_read", "weather rows read", ",d"),
    Field("n_weather_rows_unused", "  without a reading", ",d"),
    Field("n_weather_rows_rejected", "  rejected", ",d"),
    Field("n_weather_repeats_merged", "  exact repeats merged", ",d"),
    Field("n_weather_clipped", "  above 100 % read as 100 %", ",d"),
    Field("n_weather_days_too_few", "days with too few readings for a mean", ",d"),
    Field("n_weather_days", "days with a daily mean RH", ",d"),
    Field("tz", "days are local calendar days in",
          empty="(no --tz) the date written in each timestamp"),
    Field("mean_speed_kmh", "mean speed of used passes", ".2f", "km/h", empty="none used",
          get=lambda t: t.mean_speed_kmh if t.n_passes_used else None),
    Field("sd_speed_kmh", "sd of speed of used passes", ".2f", "km/h",
          empty="undefined (fewer than 2 used passes)",
          get=lambda t: t.sd_speed_kmh if t.n_passes_used > 1 else None),
)
#: The keys of a per-day table's account that are not single values.
DAY_TABLE_PARTS = ("passes_files", "rejected_by_reason")
DayTable.FIELDS = DAY_TABLE_FIELDS
DayTable.PARTS = DAY_TABLE_PARTS


def daily_counts(day: np.ndarray, squeal: np.ndarray, speed_kmh: np.ndarray) -> pd.DataFrame:
    """Passes, squeals and mean speed per local day, by :func:`numpy.bincount`.

    Parameters
    ----------
    day : array of int
        Local calendar day of each pass, days since 1970-01-01.
    squeal : array of bool
    speed_kmh : array of float
        [km/h].

    Returns
    -------
    pandas.DataFrame
        ``date``, ``n_passes``, ``n_squeal``, ``mean_speed_kmh``; only days with passes.
    """
    if day.size == 0:
        return pd.DataFrame({c: pd.Series(dtype=float) for c in
                             ("date", "n_passes", "n_squeal", "mean_speed_kmh")})
    first = int(day.min())
    index = day - first
    n = np.bincount(index)
    present = np.flatnonzero(n)
    n_squeal = np.bincount(index, weights=squeal.astype(np.float64))
    speed_sum = np.bincount(index, weights=speed_kmh)
    return pd.DataFrame({
        "date": (EPOCH + (present + first)).astype("datetime64[ns]"),
        "n_passes": n[present].astype(np.int64),
        "n_squeal": np.rint(n_squeal[present]).astype(np.int64),
        "mean_speed_kmh": speed_sum[present] / n[present],
    })


@dataclass(frozen=True)
class JoinedDays:
    """Each local day's passes joined with that day's weather (:func:`join_weather`).

    Attributes
    ----------
    days : pandas.DataFrame
        The days with passes and weather: every column of the counts, plus ``rh_percent``.
    missing : pandas.DataFrame
        ``date`` and ``n_passes`` of the days with passes but no weather.
    matched : numpy.ndarray
        Boolean mask over the rows of the counts: the day has weather.
    """

    days: pd.DataFrame
    missing: pd.DataFrame
    matched: np.ndarray


def join_weather(counts: pd.DataFrame, weather_days: pd.DataFrame) -> JoinedDays:
    """The per-day join of every read path (one site, the network engines, the speed check):
    each day's passes with that day's mean relative humidity.

    Parameters
    ----------
    counts : pandas.DataFrame
        One row per local day with passes: ``date`` (datetime64) and ``n_passes``, and any other
        per-day columns (kept).
    weather_days : pandas.DataFrame
        ``date`` and ``rh_percent`` [%], one row per local day (and ``n_readings``, kept,
        for sub-daily weather).

    Returns
    -------
    JoinedDays

    >>> counts = pd.DataFrame({"date": pd.to_datetime(["2020-01-01", "2020-01-02"]),
    ...                        "n_passes": [3, 4]})
    >>> weather = pd.DataFrame({"date": pd.to_datetime(["2020-01-02"]), "rh_percent": [55.0]})
    >>> j = join_weather(counts, weather)
    >>> j.days[["n_passes", "rh_percent"]].values.tolist(), j.missing["n_passes"].tolist()
    ([[4.0, 55.0]], [3])
    """
    rh = weather_days.set_index("date")["rh_percent"]
    matched = pd.Index(counts["date"]).isin(rh.index)
    days = counts[matched].copy()
    days["rh_percent"] = rh.reindex(days["date"]).to_numpy(float)
    if "n_readings" in weather_days.columns:
        days["n_readings"] = weather_days.set_index("date")["n_readings"].reindex(
            days["date"]).to_numpy().astype(np.int64)
    missing = counts.loc[~matched, ["date", "n_passes"]].reset_index(drop=True)
    return JoinedDays(days=days.reset_index(drop=True), missing=missing,
                      matched=np.asarray(matched, dtype=bool))


def _on_days(day: np.ndarray, dates: np.ndarray) -> np.ndarray:
    """Mask of passes whose ``day`` (days since epoch) is one of ``dates`` (datetime64)."""
    if day.size == 0 or dates.size == 0:
        return np.zeros(day.size, dtype=bool)
    first = int(day.min())
    lookup = np.zeros(int(day.max()) - first + 1, dtype=bool)
    wanted = (dates.astype("datetime64[D]") - EPOCH).astype(np.int64) - first
    lookup[wanted[(wanted >= 0) & (wanted < lookup.size)]] = True
    return lookup[day - first]


def load_days(passes_path, weather_path, tz: str | None = None, lenient: bool = False,
              rejects_path=None, max_speed_kmh: float = MAX_SPEED_KMH,
              rail_temperature=None, reading: ReadOptions | None = None) -> DayTable:
    """Read, validate and aggregate a field campaign into the per-day table (the ``table`` of
    :func:`load_site`, with the same parameters)."""
    return load_site(passes_path, weather_path, tz, lenient, rejects_path, max_speed_kmh,
                     rail_temperature, reading).table


@dataclass(frozen=True)
class SiteData:
    """A site read once: the per-day table and the validated passes behind it.

    Attributes
    ----------
    table : DayTable
    passes : squeal.io.passes.PassArrays
        Every valid pass (``day``, ``speed_kmh``, ``squeal``), for pass-level analyses.
    """

    table: DayTable
    passes: object


def load_site(passes_path, weather_path, tz: str | None = None, lenient: bool = False,
              rejects_path=None, max_speed_kmh: float = MAX_SPEED_KMH,
              rail_temperature=None, reading: ReadOptions | None = None) -> SiteData:
    """Read, validate and aggregate a field campaign into the per-day table, keeping the passes.

    The one read path of a site: the manifest check (:func:`squeal.io.manifest.verify_inputs`),
    the passes and weather readers, and the per-day join (:func:`join_weather`).

    Parameters
    ----------
    passes_path : str, Path or sequence of them
        Passes file(s), CSV or Parquet (schema in the module docstring): files, folders of
        files or shell-style patterns, read as one site in order
        (:func:`squeal.io.inputs.expand_paths`).
    weather_path : str, Path or sequence of them
        Weather file(s): daily, sub-daily, or BoM formats (detected).
    tz : str, optional
        Time zone of the site (an IANA name such as ``"Australia/Adelaide"`` or a fixed offset
        such as ``"+10:00"``): defines the local day.
    lenient : bool
        Set bad rows aside instead of stopping at the first one.
    rejects_path : str or Path, optional
        Where to write the rejected rows (CSV) -- written whenever given.
    max_speed_kmh : float
        Ceiling of a plausible speed [km/h]; faster rows are bad rows.
    rail_temperature : squeal.physics.railtemperature.RailTemperatureAssumption, optional
        Use the RH at the rail surface, with the rail's temperature from this assumption
        (BoM half-hourly weather only; :func:`squeal.io.weather.read_bom_half_hourly`).
    reading : squeal.io.inputs.ReadOptions, optional
        Format files, the weather's own zone, the fewest readings of a day, dropping exact
        repeats.

    Returns
    -------
    SiteData
    """
    weather_paths = expand_paths(weather_path, "weather", suffixes=None)  # patterns too
    reading = reading or ReadOptions()
    passes_files = expand_paths(passes_path)
    manifest.verify_inputs(passes_files, weather_paths)  # one campaign; each reader checks too
    site = FirstSite()  # the one site that passes and weather may name
    passes = validated_passes(passes_files, tz, lenient, max_speed_kmh=max_speed_kmh,
                              fmt=reading.passes_format, drop_repeats=reading.drop_repeats,
                              site=site)
    weather = read_weather(weather_paths, tz, lenient, rail_temperature=rail_temperature,
                           fmt=reading.weather_format, text_tz=reading.weather_tz,
                           min_readings=reading.min_readings, site=site)
    joined = join_weather(daily_counts(passes.day, passes.squeal, passes.speed_kmh),
                          weather.days)
    used, missing = joined.days, joined.missing
    columns = list(DAY_COLUMNS) + (["n_readings"] if "n_readings" in used.columns else [])
    n_used = int(used["n_passes"].sum())
    on_used = _on_days(passes.day, used["date"].to_numpy())
    speeds = passes.speed_kmh[on_used]
    mean = float(speeds.mean()) if n_used else float("nan")
    sd = float(speeds.std(ddof=1)) if n_used > 1 else float("nan")
    rejects = pd.DataFrame(passes.rejects, columns=empty_rejects().columns)
    if len(weather.rejects):
        rejects = pd.concat([rejects, weather.rejects], ignore_index=True)
    table = DayTable(
        days=used[columns].reset_index(drop=True),
        mean_speed_kmh=mean,
        sd_speed_kmh=sd,
        n_passes_read=int(passes.n_read),
        n_passes_used=n_used,
        n_passes_rejected=int(passes.n_read - passes.good.sum()),
        n_passes_duplicate=int(passes.n_duplicate),
        n_passes_without_weather=int(missing["n_passes"].sum()),
        n_days_without_weather=len(missing),
        days_without_weather=missing,
        n_weather_days=len(weather.days),
        weather_format=weather.source_format,
        rejects=rejects,
        n_weather_rows_read=int(weather.n_rows_read),
        n_weather_rows_unused=int(weather.n_rows_unused),
        n_weather_rows_rejected=len(weather.rejects),
        tz=check_time_zone(tz),
        weather_notes=tuple(weather.notes),
        n_passes_repeated=int(passes.n_repeated),
        n_passes_repeats_dropped=int(passes.n_repeats_dropped),
        n_passes_dst_resolved=int(passes.n_resolved),
        passes_files={f.file: f.n_read for f in passes.files},
        n_weather_repeats_merged=int(weather.n_repeats_merged),
        n_weather_clipped=int(weather.n_clipped),
        n_weather_days_too_few=int(weather.n_days_too_few),
    )
    if rejects_path is not None:
        write_rejects(rejects, rejects_path)
    return SiteData(table=table, passes=passes)


def write_rejects(rejects: pd.DataFrame, path) -> None:
    """Write rejected rows: ``file,line,column,reason,value`` (line = row for Parquet), in the
    format the name asks for (:func:`squeal.io.safeio.write_table`: ``.csv``, ``.csv.gz``,
    ``.parquet``).

    Atomic (:func:`squeal.io.safeio.atomic_output`): an earlier file at ``path`` is replaced only by
    a complete new one. File names that are not UTF-8 are written as :func:`shown_path` shows
    them.
    """
    rejects = rejects.copy()
    rejects["file"] = [shown_path(f) for f in rejects["file"]]
    safeio.write_table(rejects, path, "--rejects")



def write_days(days: pd.DataFrame, path_or_buffer) -> None:
    """Write the per-day table with ISO dates: to a path in the format its name asks for
    (:func:`squeal.io.safeio.write_table`: CSV, gzip CSV or Parquet, atomically), to a buffer as
    CSV. Numbers in CSV have 6 significant digits, in Parquet full precision.

    A table holding a non-finite number is refused (:class:`~squeal.errors.SquealError`): no
    ``inf`` or ``nan`` ever reaches the file.
    """
    numbers = days.select_dtypes("number").to_numpy(dtype=float)
    if numbers.size and not np.isfinite(numbers).all():
        raise SquealError("the per-day table holds a non-finite number; nothing written")
    if isinstance(path_or_buffer, (str, Path)):
        safeio.write_table(days, path_or_buffer, "--out", float_format="%.6g",
                           date_columns=("date",))
        return
    out = days.copy()
    out["date"] = pd.DatetimeIndex(out["date"]).strftime("%Y-%m-%d")
    out.to_csv(path_or_buffer, index=False, lineterminator="\n", float_format="%.6g")


def days_from_csv(path_or_buffer) -> pd.DataFrame:
    """Read back a per-day table written by :func:`write_days` (``date`` as datetime64[ns])."""
    if isinstance(path_or_buffer, str) and "\n" in path_or_buffer:
        path_or_buffer = io.StringIO(path_or_buffer)
    frame = pd.read_csv(path_or_buffer)
    frame["date"] = pd.to_datetime(frame["date"]).astype("datetime64[ns]")
    return frame
