"""The per-(site, local day) table of a whole network, by one of three engines.

``squeal days --by site`` and ``squeal fit --by site`` read a network (the layout of
:mod:`squeal.io.network`): many sites, each in its own time zone, each with many Parquet files.
Three engines compute the same table -- per site and local calendar day: passes, squeal events,
the day's mean speed, joined with the day's mean relative humidity -- and the same account of
every row read, per site and in total:

    n_passes_read = n_passes_used + n_passes_rejected + n_passes_without_weather

- ``pandas``: each file through the one-site reader (:func:`squeal.io.passes.validated_passes`),
  one file at a time; memory bounded by the largest file.
- ``duckdb``: the embedded default for a folder. Each site's files are aggregated by one DuckDB
  query that streams the Parquet files, so memory is bounded by the number of (site, day)
  groups, not by rows. The query also counts, per file, the rows that *might* be bad (a test at
  least as strict as the reader's); any file with such a row, or whose column types or
  statistics the query does not handle, goes through the one-site reader instead -- so the
  validation, its reasons, the strict-mode error and the rejected rows are the reader's own.
- ``dask``: the same per-file aggregation as ``pandas``, one task per file, on a
  ``dask.distributed`` cluster (an address ``tcp://HOST:PORT``, or a local cluster of worker
  processes).

Local days: a pass belongs to the calendar day of its instant in its site's zone. DuckDB gets the
zone's UTC offsets as a small search tree over the instants (the offsets sampled every 15 min of
UTC over the data's span, as :func:`squeal.io.passes.local_day_from_instant` does), so all three
engines use the same offsets from the same IANA database (``tzdata``).

Partial aggregates of a (site, day) -- count n, squeal count, speed sum S and the sum of squared
deviations from the group mean M2 -- combine exactly (Chan et al.'s pairwise update), so the
mean speed of a day and the mean and standard deviation (ddof = 1) of the used passes' speeds
(kappa, eq 15) agree between engines to rounding.

Modules: :mod:`~squeal.io.engines.aggregates` (partial aggregates per day),
:mod:`~squeal.io.engines.reader` (engine ``pandas``: the one-site reader per file),
:mod:`~squeal.io.engines.duckdb_engine`, :mod:`~squeal.io.engines.dask_engine`,
:mod:`~squeal.io.engines.network_weather`, :mod:`~squeal.io.engines.repeats` (the same passes in
two files of a site, refused before any engine runs) and :mod:`~squeal.io.engines.network_days`
(the table and its accounting).
"""

from squeal.io.engines.aggregates import FileAggregate, combine_groups, groups_of_passes
from squeal.io.engines.dask_engine import default_workers
from squeal.io.engines.duckdb_engine import zone_offsets
from squeal.io.engines.network_days import (
                                         ENGINES,
                                         SITE_DAY_COLUMNS,
                                         NetworkDays,
                                         choose_engine,
                                         load_network_days,
                                         network_files,
                                         write_site_days,
)
from squeal.io.engines.network_weather import (
                                         NetworkWeather,
                                         read_network_weather,
                                         read_site_weather,
)
from squeal.io.engines.reader import aggregate_file, aggregate_file_by_site_column

__all__ = ["ENGINES", "SITE_DAY_COLUMNS", "FileAggregate", "NetworkDays", "NetworkWeather",
           "aggregate_file", "aggregate_file_by_site_column", "choose_engine", "combine_groups",
           "default_workers", "groups_of_passes", "load_network_days", "network_files",
           "read_network_weather", "read_site_weather", "write_site_days", "zone_offsets"]
