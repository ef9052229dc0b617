"""Benchmark: ``squeal fit`` end to end on 3 years of axle passes (~2.3 million rows, Parquet).

Simulates the synthetic stand-in campaign (seed 0, 3 years), writes it as Parquet, and times the
installed ``squeal fit --json`` command as a user runs it -- a new process each time, so Python
start-up, imports, reading, validation, daily aggregation, binning, the fit and its
delete-one-month jackknife are all included -- for both methods. Target: under 3 s on
the project's 2-core machine. With ``--chapters`` it also times the field-fit and reproduction
chapters under papermill at their book sizes (target: under 30 s each).

    .venv/bin/python benchmarks/bench_fit.py [--repeat 5] [--chapters]

Prints one line per measurement (median of the repeats after one warm-up run); exits 1 if a
target is missed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from squeal.studies import campaign_files, synthetic

SQUEAL = Path(sys.executable).with_name("squeal")
TZ = "Australia/Adelaide"
TARGET_FIT_S = 3.0
TARGET_CHAPTER_S = 30.0
CHAPTERS = ("field-fit", "reproduction")


def timed(command: list[str]) -> tuple[float, str]:
    start = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True, check=True)
    return time.perf_counter() - start, result.stdout


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--chapters", action="store_true", help="also time the two chapters")
    args = parser.parse_args(argv)
    status = 0
    with tempfile.TemporaryDirectory() as tmp:
        campaign = synthetic.simulate_campaign(seed=0, years=3, progress=False)
        paths = campaign_files.write_campaign(campaign, tmp, format="parquet", progress=False)
        n = len(campaign.passes)
        for method in ("bins", "mle"):
            command = [str(SQUEAL), "fit", "--passes", str(paths["passes"]), "--weather",
                       str(paths["weather"]), "--tz", TZ, "--method", method, "--json"]
            timed(command)  # warm-up (file cache)
            runs = [timed(command) for _ in range(args.repeat)]
            out = json.loads(runs[-1][1])
            assert out["n_passes_read"] == n
            median = statistics.median(t for t, _ in runs)
            ok = median < TARGET_FIT_S
            status |= not ok
            print(f"squeal fit --method {method}: {n} passes, {out['n_days']} days: "
                  f"median {median:.2f} s (min {min(t for t, _ in runs):.2f}, "
                  f"max {max(t for t, _ in runs):.2f}; target < {TARGET_FIT_S:.0f} s) "
                  f"{'ok' if ok else 'MISSED'}")
    if args.chapters:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from chapter_runner import execute_chapter

        for name in CHAPTERS:
            start = time.perf_counter()
            execute_chapter(name)
            elapsed = time.perf_counter() - start
            ok = elapsed < TARGET_CHAPTER_S
            status |= not ok
            print(f"{name} chapter (papermill, book sizes): {elapsed:.1f} s "
                  f"(target < {TARGET_CHAPTER_S:.0f} s) {'ok' if ok else 'MISSED'}")
    return int(status)


if __name__ == "__main__":
    raise SystemExit(main())
