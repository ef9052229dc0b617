"""A site's or a network's analysis: read once, fit every method, report.

- :mod:`.site` -- one site (``squeal fit``, ``squeal check-speed``);
- :mod:`.network_analysis` -- per-site fits and the pooled fit of a network;
- :mod:`.railhumidity` -- the day table at the rail surface instead of in the air.

May import: everything below it (core, cache, io, physics, stats). Not studies or the CLI.
"""
