"""Benchmark: the per-(site, local day) table of a SYNTHETIC network at 10^7, 10^8 (and 10^9) rows.

For each size it writes (once, cached under ``data/generated/``) a synthetic network of 12 sites
in 3 zones (:func:`squeal.studies.network.simulate_network`) and times, each in its own process,
with
the peak memory of the process tree (resident set, sampled every 50 ms with psutil):

- ``squeal days --by site --engine duckdb`` (read, check, aggregate, join weather, write the
  table as Parquet);
- bare DuckDB SQL over the same files: the same (site, local day) aggregation with DuckDB's own
  time-zone conversion, no checks, no weather join -- the bound the engine is compared with;
- with ``--dask``: ``squeal days --by site --engine dask --workers 2`` (a local cluster of two
  worker processes, started and stopped by the run; its peak memory includes the workers).

Target at 10^8 rows: the engine within 2x the bare SQL's time and within 1.5 GB peak.

The 10^9-row network (``--rows 1e9``) is not simulated afresh: it is ten copies of the 10^8-row
network's files under new site ids (ten times the bytes and rows; copies, not hard links,
which ``squeal`` refuses when one file is reached twice in a passes folder). The copies are
fresh in the page cache when first timed, as a 4 GB network is on a 24 GB machine after one
read. The machine is shared with other
jobs: timings are noisy; one run per size, each row with the commit measured and the one-minute
load average before and after it (``load_before``, ``load_after``).

    .venv/bin/python benchmarks/bench_network.py --rows 1e7 1e8 [--dask] \
        [--results benchmarks/results/network.csv]

Prints one line per measurement and, with ``--results``, writes them as CSV (the table the
user guide shows).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

import psutil

from squeal import paths
from squeal.io import network
from squeal.studies import network as synthetic_network

N_SITES = 12
MEAN_AXLES_PER_DAY = 1600.0  # the middle of NetworkDesign.traffic_range
BIN = Path(sys.executable).parent

BARE_SQL = """
import sys, duckdb
root, out = sys.argv[1], sys.argv[2]
con = duckdb.connect()
con.execute(f"CREATE TABLE sites AS SELECT * FROM read_csv('{root}/sites.csv')")
con.execute(f'''
COPY (
  SELECT p.site, CAST(timezone(s.tz, p.timestamp) AS DATE) AS date, count(*) AS n_passes,
         sum(CAST(p.squeal AS INTEGER)) AS n_squeal, avg(p.speed_kmh) AS mean_speed_kmh
  FROM read_parquet('{root}/passes/*/*/*.parquet', hive_partitioning = true) AS p
  JOIN sites AS s ON p.site = s.site
  GROUP BY ALL
) TO '{out}' (FORMAT parquet)''')
"""


def measure(cmd: list[str]) -> tuple[float, float]:
    """(wall seconds, peak resident MB of the process and its children)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ps = psutil.Process(proc.pid)
    peak = 0
    while proc.poll() is None:
        try:
            rss = ps.memory_info().rss + sum(c.memory_info().rss
                                             for c in ps.children(recursive=True))
            peak = max(peak, rss)
        except psutil.Error:
            pass
        time.sleep(0.05)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}\n{proc.stderr.read().decode()[-2000:]}")
    return seconds, peak / 2**20


def network_of(rows: float, root: Path) -> Path:
    """The cached synthetic network of about ``rows`` rows (12 sites, 3 zones)."""
    out = root / f"bench_network_{rows:.0e}".replace("+", "")
    if (out / "truth.json").exists() and (rows < 5e8 or json.loads(
            (out / "truth.json").read_text()).get("copied") == "files"):
        return out
    if rows >= 5e8:  # ten copies of the 10^8 network's files under new site ids
        base = network_of(rows / 10, root)
        tmp = out.with_name(out.name + ".partial")
        shutil.rmtree(tmp, ignore_errors=True)
        (tmp / "passes").mkdir(parents=True)
        sites = [ln.split(",") for ln in (base / "sites.csv").read_text().split()[1:]]
        weather = (base / "weather.csv").read_text().splitlines()
        new_sites, new_weather = ["site,tz"], [weather[0]]
        for copy in range(10):
            for site, tz in sites:
                new = f"{site}c{copy}"
                new_sites.append(f"{new},{tz}")
                for f in sorted((base / "passes" / f"site={site}").rglob("*.parquet")):
                    target = tmp / "passes" / f"site={new}" / f.relative_to(
                        base / "passes" / f"site={site}")
                    target.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(f, target)
                new_weather += [f"{new},{w.split(',', 1)[1]}" for w in weather[1:]
                                if w.split(",", 1)[0] == site]
        (tmp / "sites.csv").write_text("\n".join(new_sites) + "\n")
        (tmp / "weather.csv").write_text("\n".join(new_weather) + "\n")
        truth = json.loads((base / "truth.json").read_text())
        (tmp / "truth.json").write_text(json.dumps({
            "synthetic": True, "copies_of": str(base), "n_copies": 10, "copied": "files",
            "n_passes": 10 * truth["n_passes"]}) + "\n")
        tmp.rename(out)
        return out
    years = rows / (N_SITES * 365.25 * MEAN_AXLES_PER_DAY)
    tmp = out.with_name(out.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    synthetic_network.simulate_network(tmp, n_sites=N_SITES, seed=0, years=round(years, 3),
                             progress=False)
    tmp.rename(out)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=float, nargs="+", default=[1e7, 1e8])
    parser.add_argument("--dask", action="store_true", help="also time the dask engine")
    parser.add_argument("--data", type=Path, default=paths.GENERATED)
    parser.add_argument("--results", type=Path, help="write the measurements here (CSV)")
    args = parser.parse_args(argv)

    commit = subprocess.run(["git", "-C", str(paths.ROOT), "rev-parse", "--short=7", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    records = []
    for rows in args.rows:
        root = network_of(rows, args.data)
        truth = json.loads((root / "truth.json").read_text())
        n = int(truth["n_passes"])
        files = sum(1 for _ in (root / "passes").rglob("*.parquet"))
        out = root / "days.parquet"
        common = ["days", "--passes", str(root / "passes"), "--weather",
                  str(root / "weather.csv"), "--sites", str(root / "sites.csv"), "--by", "site",
                  "--out", str(out)]
        runs = [("bare DuckDB SQL", [sys.executable, "-c", BARE_SQL, str(root),
                                     str(root / "bare.parquet")]),
                ("squeal days --engine duckdb", [str(BIN / "squeal"), *common,
                                                 "--engine", "duckdb"])]
        if args.dask:
            runs.append(("squeal days --engine dask --workers 2",
                         [str(BIN / "squeal"), *common, "--engine", "dask", "--workers", "2"]))
        for name, cmd in runs:
            load = os.getloadavg()[0]
            seconds, peak_mb = measure(cmd)
            records.append({"rows": n, "sites": len(network.read_sites(root / "sites.csv")),
                            "files": files, "pipeline": name, "seconds": round(seconds, 2),
                            "peak_mb": round(peak_mb), "cpus": os.cpu_count(),
                            "machine": platform.machine(), "commit": commit,
                            "load_before": round(load, 2),
                            "load_after": round(os.getloadavg()[0], 2)})
            print(f"{n:>13,d} rows {files:>5d} files  {name:<40} {seconds:8.2f} s "
                  f"{peak_mb:8.0f} MB", flush=True)
        by = {r["pipeline"]: r for r in records if r["rows"] == n}
        engine, bare = by["squeal days --engine duckdb"], by["bare DuckDB SQL"]
        print(f"  engine / bare SQL: {engine['seconds'] / bare['seconds']:.2f} x time "
              f"(target <= 2), engine peak {engine['peak_mb']} MB (target <= 1536 at 1e8)",
              flush=True)
    if args.results:
        args.results.parent.mkdir(parents=True, exist_ok=True)
        with args.results.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(records[0]), lineterminator="\n")
            writer.writeheader()
            writer.writerows(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
