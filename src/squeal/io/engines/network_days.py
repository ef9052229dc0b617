"""The network's per-(site, local day) table: files found, the chosen engine run, weather
joined, and the account of every row read (:func:`load_network_days`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from squeal.errors import InputError, SquealError
from squeal.io import daytable, passes, tables, timestamps
from squeal.io import network as nw
from squeal.io.engines.aggregates import combine_groups, speed_moments
from squeal.io.engines.dask_engine import aggregate_dask
from squeal.io.engines.duckdb_engine import aggregate_duckdb
from squeal.io.engines.network_weather import read_network_weather
from squeal.io.engines.reader import aggregate_one
from squeal.io.engines.repeats import check_repeated_rows
from squeal.io.inputs import DEFAULT_MIN_READINGS
from squeal.results import Field, Reported, Summary, Table, field_values

ENGINES = ("auto", "pandas", "duckdb", "dask")
SITE_DAY_COLUMNS = ("site", *daytable.DAY_COLUMNS)


@dataclass
class NetworkDays(Reported):
    """Per-site day tables (:class:`squeal.io.daytable.DayTable`) of a network and the totals.

    ``days`` stacks them: ``site, date, n_passes, n_squeal, rh_percent, mean_speed_kmh``,
    sorted by site and date. ``rejects`` are every rejected row, passes files in path order
    then weather.
    """

    sites: dict[str, daytable.DayTable]
    days: pd.DataFrame
    rejects: pd.DataFrame
    engine: str
    n_weather_rows_read: int
    n_weather_rows_unused: int
    n_weather_rows_rejected: int
    weather_format: str
    sites_without_passes: list[str] = field(default_factory=list)
    #: Rows of files with a ``site`` column whose site id is missing or bad (rejected, and
    #: counted in the totals only: they belong to no site).
    n_passes_without_site: int = 0

    def total(self, name: str) -> int:
        """Sum over sites of a DayTable count, e.g. ``total("n_passes_read")``; rows without a
        site count in ``n_passes_read`` and ``n_passes_rejected``."""
        extra = self.n_passes_without_site if name in ("n_passes_read",
                                                        "n_passes_rejected") else 0
        return int(sum(getattr(t, name) for t in self.sites.values())) + extra

    def accounting_holds(self) -> bool:
        """read = used + rejected + without weather, for every site and in total."""
        return all(t.accounting_holds() for t in self.sites.values()) and (
            self.total("n_passes_read") == self.total("n_passes_used")
            + self.total("n_passes_rejected") + self.total("n_passes_without_weather"))

    def totals(self) -> dict:
        """The network's accounting totals (passes and weather rows,
        :data:`NETWORK_TOTAL_FIELDS`)."""
        return field_values(self, NETWORK_TOTAL_FIELDS)

    def to_frame(self) -> pd.DataFrame:
        """The accounting, one row per site (:data:`SITE_ACCOUNT_FIELDS`): zone, passes read,
        used, rejected, without weather, days with weather."""
        return pd.DataFrame([self._site_account(s) for s in self.sites],
                            columns=["site", *(f.key for f in SITE_ACCOUNT_FIELDS)])

    def _site_account(self, site: str) -> dict:
        return {"site": site, **field_values(self.sites[site], SITE_ACCOUNT_FIELDS)}

    def as_dict(self) -> dict:
        """The totals, the engine, the weather format and the accounting of every site."""
        return {**self.totals(), "engine": self.engine, "weather_format": self.weather_format,
                "sites_without_passes": list(self.sites_without_passes),
                "sites": [self._site_account(s) for s in self.sites]}

    def summary(self) -> Summary:
        """The accounting per site and in total, for a person (:class:`squeal.results.Summary`:
        text, HTML, ``to_frame()``)."""
        return Summary("Per-(site, local day) table of the network",
                       [self.accounting_table()], self.accounting_notes())

    def accounting_table(self, caption: str = "") -> Table:
        """The accounting of every site and the network's total (:data:`SITE_ACCOUNT_FIELDS`)."""
        shown = SITE_ACCOUNT_FIELDS
        rows = [[f.text(d) for f in shown] for d in self.sites.values()]
        t = self.totals()
        rows.append([""] + [format(v, ",d") for v in (
            t["n_passes_read"], t["n_passes_used"], t["n_passes_rejected"],
            t["n_passes_without_weather"], len(self.days))])
        frame = pd.DataFrame(rows, columns=[f.heading for f in shown],
                             index=pd.Index([*self.sites, "total"], name="site"))
        return Table(frame, caption)

    def accounting_notes(self) -> list[str]:
        """What the accounting table means and the weather rows read."""
        t = self.totals()
        notes = ["passes read = used + rejected + on days without weather, per site and in "
                 "total" + ("" if self.accounting_holds() else " DOES NOT HOLD")
                 + f" (engine {self.engine})",
                 f"weather ({self.weather_format}): {t['n_weather_rows_read']:,d} rows read, "
                 f"{t['n_weather_rows_unused']:,d} without a reading, "
                 f"{t['n_weather_rows_rejected']:,d} rejected"]
        if self.sites_without_passes:
            notes.append("weather for sites without passes (not used): "
                         + ", ".join(self.sites_without_passes))
        return notes


#: The accounting of one site of a network (its :class:`squeal.io.daytable.DayTable`), in the
#: order of :meth:`NetworkDays.to_frame` (after ``site``), its JSON and its report.
SITE_ACCOUNT_FIELDS = (
    Field("tz", "zone", empty="(as written)"),
    Field("n_passes_read", "read", ",d"),
    Field("n_passes_used", "used", ",d"),
    Field("n_passes_rejected", "rejected", ",d"),
    Field("n_passes_without_weather", "no weather", ",d"),
    Field("n_days", "days", ",d", get=lambda d: len(d.days)),
)

#: The network's totals (:meth:`NetworkDays.totals`, the totals of ``squeal fit --by site
#: --json``).
NETWORK_TOTAL_FIELDS = (
    Field("n_sites", "sites", "d", get=lambda n: len(n.sites)),
    *(Field(k, k, ",d", get=lambda n, k=k: n.total(k)) for k in (
        "n_passes_read", "n_passes_used", "n_passes_rejected", "n_passes_without_weather",
        "n_days_without_weather")),
    *(Field(k, k, ",d", get=lambda n, k=k: int(getattr(n, k))) for k in (
        "n_weather_rows_read", "n_weather_rows_unused", "n_weather_rows_rejected")),
)
NetworkDays.FIELDS = (*NETWORK_TOTAL_FIELDS, Field("engine", "engine"),
                      Field("weather_format", "weather format"))
NetworkDays.PARTS = ("sites_without_passes", "sites")


def choose_engine(engine: str, passes_path) -> str:
    """``auto``: duckdb for a folder, pandas for a single file."""
    if engine not in ENGINES:
        raise SquealError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if engine != "auto":
        return engine
    return "duckdb" if Path(passes_path).is_dir() else "pandas"


def network_files(passes_path) -> list[nw.PassesFile]:
    """The passes files of ``--passes``: a folder (the network layout) or one file, whose
    site is its ``site=<id>`` folder, else its ``site`` column, else ``"site"``."""
    path = Path(passes_path)
    if path.is_dir():
        return nw.find_passes_files(path)
    if not path.exists():
        raise InputError(path, "passes file not found")
    site = nw.site_of_path(path.resolve(), Path(path.resolve().anchor))
    column = nw.has_site_column(path)
    if site is None:
        site = None if column else "site"
    return [nw.PassesFile(path, site, column)]


def load_network_days(passes_path, weather_paths, sites_path=None, tz: str | None = None,
                      lenient: bool = False, rejects_path=None, engine: str = "auto",
                      scheduler: str | None = None, workers: int = 2,
                      threads: int | None = None,
                      max_speed_kmh: float = passes.MAX_SPEED_KMH,
                      min_readings: int = DEFAULT_MIN_READINGS) -> NetworkDays:
    """Read, validate and aggregate a network into per-site day tables.

    Parameters
    ----------
    passes_path : str or Path
        A folder of Parquet files below ``site=<id>/`` folders (searched recursively), or one
        passes file.
    weather_paths : sequence of paths
        See :func:`read_network_weather`.
    sites_path : str or Path, optional
        ``site,tz`` table (:func:`squeal.io.network.read_sites`); ``tz`` is the zone of sites
        not listed.
    engine : {"auto", "pandas", "duckdb", "dask"}
    scheduler, workers
        Dask only: a scheduler address, or the number of local worker processes.
    threads
        DuckDB only: its number of threads (default: all cores).
    max_speed_kmh
        A faster pass is a bad row (as for one site).
    min_readings
        Fewest sub-daily weather readings of a day for its mean (:mod:`squeal.io.humidity`).
    """
    tz = timestamps.check_time_zone(tz)
    zones = nw.read_sites(sites_path) if sites_path is not None else {}

    def zone_of(site: str) -> str | None:
        return zones.get(site, tz)

    engine = choose_engine(engine, passes_path)
    files = network_files(passes_path)
    if Path(passes_path).is_dir():
        nw.verify_network(passes_path, files, [*weather_paths, sites_path])
        check_repeated_rows(files)  # the same passes in two files of a site
    if engine == "pandas":
        aggregates = [a for f in files
                      for a in aggregate_one(f, zone_of, lenient, max_speed_kmh=max_speed_kmh)]
    elif engine == "duckdb":
        aggregates = aggregate_duckdb(files, zone_of, lenient, max_speed_kmh, threads=threads)
    else:
        aggregates = aggregate_dask(files, zone_of, lenient, max_speed_kmh, scheduler, workers)
    site_names = sorted({a.site for a in aggregates if a.site})
    unattributed = [a for a in aggregates if not a.site]
    weather = read_network_weather(weather_paths, site_names, zone_of, lenient, min_readings)
    order = {str(f.path): k for k, f in enumerate(files)}
    by_column = {str(f.path) for f in files if f.site_column}  # rejects split by site
    passes_rejects = sorted((r for a in aggregates for r in a.rejects), key=lambda r: (
        order.get(r[0], -1), (r[1] or 0) if r[0] in by_column else 0))
    per_site: dict[str, daytable.DayTable] = {}
    stacked = []
    for s in site_names:
        mine = [a for a in aggregates if a.site == s]
        groups = combine_groups([a.groups for a in mine])
        w = weather.by_site.get(s)
        weather_days = (w.days if w is not None else pd.DataFrame(
            {"date": pd.DatetimeIndex([], dtype="datetime64[ns]"), "rh_percent": []}))
        counts = pd.DataFrame({
            "date": (tables.EPOCH + groups["day"].to_numpy()).astype("datetime64[ns]"),
            "n_passes": groups["n"].to_numpy(np.int64),
            "n_squeal": groups["n_squeal"].to_numpy(np.int64),
            "mean_speed_kmh": (groups["speed_sum"] / groups["n"]).to_numpy(float),
        })
        joined = daytable.join_weather(counts, weather_days)
        mean, sd = speed_moments(groups[joined.matched])
        days = joined.days[list(daytable.DAY_COLUMNS)]
        missing = joined.missing
        n_read = sum(a.n_read for a in mine)
        n_good = sum(a.n_good for a in mine)
        site_rejects = [r for a in mine for r in a.rejects]
        rejects = pd.DataFrame(site_rejects, columns=tables.empty_rejects().columns) \
            if site_rejects else tables.empty_rejects()
        if w is not None and len(w.rejects):
            rejects = pd.concat([rejects, w.rejects], ignore_index=True)
        per_site[s] = daytable.DayTable(
            days=days, mean_speed_kmh=mean, sd_speed_kmh=sd, n_passes_read=int(n_read),
            n_passes_used=int(days["n_passes"].sum()), n_passes_rejected=int(n_read - n_good),
            n_passes_without_weather=int(missing["n_passes"].sum()),
            n_days_without_weather=len(missing), days_without_weather=missing,
            n_weather_days=0 if w is None else len(w.days),
            weather_format="none" if w is None else w.source_format, rejects=rejects,
            n_weather_rows_read=0 if w is None else int(w.n_rows_read),
            n_weather_rows_unused=0 if w is None else int(w.n_rows_unused),
            n_weather_rows_rejected=0 if w is None else len(w.rejects), tz=zone_of(s))
        stacked.append(days.assign(site=s))
    days = (pd.concat(stacked, ignore_index=True) if stacked else
            pd.DataFrame(columns=list(SITE_DAY_COLUMNS)))
    days = days[list(SITE_DAY_COLUMNS)].reset_index(drop=True)
    all_rejects = pd.DataFrame(passes_rejects, columns=tables.empty_rejects().columns) \
        if passes_rejects else tables.empty_rejects()
    if len(weather.rejects):
        all_rejects = pd.concat([all_rejects, weather.rejects], ignore_index=True)
    result = NetworkDays(
        sites=per_site, days=days, rejects=all_rejects, engine=engine,
        n_weather_rows_read=int(weather.n_rows_read),
        n_weather_rows_unused=int(weather.n_rows_unused),
        n_weather_rows_rejected=len(weather.rejects), weather_format=weather.source_format,
        sites_without_passes=sorted(set(weather.by_site) - set(site_names)),
        n_passes_without_site=sum(a.n_read for a in unattributed))
    if rejects_path is not None:
        daytable.write_rejects(all_rejects, rejects_path)
    return result


def write_site_days(days: pd.DataFrame, path_or_buffer) -> None:
    """Write ``site,date,n_passes,n_squeal,rh_percent,mean_speed_kmh`` as
    :func:`squeal.io.daytable.write_days` writes a day table (the format by the name)."""
    daytable.write_days(days[list(SITE_DAY_COLUMNS)], path_or_buffer)
