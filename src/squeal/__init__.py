"""Executable reproduction of "Probabilistic Prediction of Wheel Squeal under Field
Humidity Variation".

The package is layered; each layer imports only from the layers above it in this list
(``tests/core/test_layers.py`` checks it):

- the core, at the top level -- :mod:`squeal.errors` (the one-line error contract),
  :mod:`squeal.paper` (the paper's published constants, with equation numbers and units),
  :mod:`squeal.models` (eqs 9, 14, 15, 16: friction against humidity and the probability of
  squeal per pass), :mod:`squeal.results` (the Summary every result returns) and
  :mod:`squeal.paths` (where the project's files live);
- :mod:`squeal.cache` -- results of slow deterministic computations kept on disk;
- :mod:`squeal.io` -- reading passes and weather, the per-day table, manifests, safe writes,
  the network layout and its engines (pandas, DuckDB, Dask);
- :mod:`squeal.physics` -- creep law, wheel mode, squeal criterion, rail-surface humidity;
- :mod:`squeal.stats` -- fitting eq (16) to daily counts, intervals, diagnostics, rival models;
- :mod:`squeal.analysis` -- a site's or a network's analysis (``squeal fit``);
- :mod:`squeal.studies` -- the SYNTHETIC stand-in campaigns and the studies run on them;
- :mod:`squeal.book`, :mod:`squeal.plotting`, :mod:`squeal.cli` -- what the book, the figures
  and the ``squeal`` command need.
"""

__version__ = "0.1.0"
