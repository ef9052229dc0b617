"""Benchmark: read + validate + aggregate 3 years of axle passes (~2.3 million rows).

Times :func:`squeal.io.daytable.load_days` on the synthetic stand-in campaign (seed 0, 3 years)
written as Parquet and as CSV, and, in the same run, a lower bound: numpy ``bincount`` over
pre-parsed day indices (passes, squeals and speed sums per day -- the aggregation alone, with no
reading, parsing or checking). Targets: Parquet pipeline within 1 s and within 10x of
the bound on the project's 2-core machine.

    .venv/bin/python benchmarks/bench_fielddata.py [--repeat 5] [--keep DIR]

Prints one line per measurement (median of the repeats, after one warm-up call) and whether the
targets are met; exits 1 if they are not.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from squeal.io import daytable, passes
from squeal.studies import campaign_files, synthetic

TZ = "Australia/Adelaide"


def median_time(fn, repeat: int) -> tuple[float, float]:
    """(first call, median of ``repeat`` further calls) in seconds."""
    t0 = time.perf_counter()
    fn()
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return first, statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--keep", type=Path, help="write the campaign here (default: a temp dir)")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        out = args.keep or Path(tmp)
        campaign = synthetic.simulate_campaign(seed=0, years=3, progress=False)
        pq_paths = campaign_files.write_campaign(campaign, out / "parquet", format="parquet",
                                            progress=False)
        csv_paths = campaign_files.write_campaign(campaign, out / "csv", format="csv",
                                             progress=False)
        n = len(campaign.passes)
        sizes = {k: p["passes"].stat().st_size / 2**20 for k, p in
                 (("parquet", pq_paths), ("csv", csv_paths))}

        def pipeline(paths):
            return lambda: daytable.load_days(paths["passes"], paths["weather"], tz=TZ)

        table = pipeline(pq_paths)()
        assert table.accounting_holds() and table.n_passes_read == n

        arrays = passes.validated_passes(pq_paths["passes"], tz=TZ)
        day, squeal, speed = arrays.day, arrays.squeal, arrays.speed_kmh
        index = day - day.min()
        squeal_f = squeal.astype(np.float64)

        def bound():
            np.bincount(index)
            np.bincount(index, weights=squeal_f)
            np.bincount(index, weights=speed)

        first_pq, t_pq = median_time(pipeline(pq_paths), args.repeat)
        first_csv, t_csv = median_time(pipeline(csv_paths), max(1, args.repeat // 2))
        _, t_bound = median_time(bound, 20)

    cores = os.cpu_count()
    print(f"rows: {n} axle passes over {len(table.days)} days; cores: {cores}")
    print(f"files: passes.parquet {sizes['parquet']:.1f} MiB, passes.csv {sizes['csv']:.1f} MiB")
    print(f"lower bound (3 x numpy bincount, pre-parsed days): {t_bound * 1e3:8.1f} ms")
    print(f"load_days, Parquet: median {t_pq * 1e3:8.1f} ms  (first call {first_pq * 1e3:.0f} ms)"
          f"  = {t_pq / t_bound:5.1f} x bound")
    print(f"load_days, CSV:     median {t_csv * 1e3:8.1f} ms  (first call {first_csv * 1e3:.0f} "
          f"ms)  = {t_csv / t_bound:5.1f} x bound")
    ok = t_pq <= 1.0 and t_pq <= 10 * t_bound
    print(f"target (Parquet <= 1 s and <= 10 x bound): {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
