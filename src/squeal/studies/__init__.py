"""Synthetic campaigns and the studies run on them (never field data).

- :mod:`.synthetic` -- the synthetic stand-in campaign: climate, traffic, squeal per pass;
- :mod:`.campaign_files` -- writing a campaign's files and manifest;
- :mod:`.synthetic_station` -- a synthetic half-hourly weather station;
- :mod:`.network` -- synthetic networks of sites;
- :mod:`.targets` -- what a fit should recover from a campaign's design (closed forms);
- :mod:`.recovery`, :mod:`.coverage`, :mod:`.joint_scatter` -- bias, spread and interval coverage
  over many campaigns;
- :mod:`.simultaneous_coverage` -- how often every site's intervals cover their targets at once.

May import: everything below it (core, cache, io, physics, stats, analysis).
"""
