"""Reading users' files and writing ours: the layer every number starts from.

- :mod:`.tables` -- tables with every row located, the one strict/lenient check engine;
- :mod:`.passes` -- axle passes: columns, time stamps, offsets and zones;
- :mod:`.weather` -- every weather reader (daily, sub-daily, the Bureau of Meteorology's formats);
- :mod:`.daytable` -- the per-day table (passes joined with weather), with the account of every row;
- :mod:`.manifest` -- the manifest beside a synthetic campaign, checked by every reader;
- :mod:`.safeio` -- atomic writes, outputs never over inputs, signals;
- :mod:`.network` -- the layout of a network of sites on disk (sites.csv, site folders, truth);
- :mod:`.engines` -- the per-(site, day) table of a network by pandas, DuckDB or Dask.

May import: the core modules (:mod:`squeal.errors`, :mod:`squeal.results`, :mod:`squeal.paths`)
and :mod:`squeal.cache`. Never the statistics, physics or anything above.
"""
