"""Benchmark: ``squeal compare`` and ``squeal check-speed`` end to end, and the chapter
"Likelihood, holdout and rival models" under papermill at its book sizes.

Simulates the synthetic stand-in campaign (seed 0, ``--years``, default 3: about 2.3 million
axle passes), writes it as Parquet, and times the installed commands as a user runs them (a new
process each time: start-up, reading, checking, aggregation and every fit included).
Targets: compare under 10 s, check-speed (a probit on every pass) under 30 s, the chapter under
30 s, on the project's 2-core machine.

    .venv/bin/python benchmarks/bench_beyond.py [--repeat 3] [--years 3] [--chapter]

Prints one line per measurement (median of the repeats after one warm-up run); exits 1 if a
target is missed.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from squeal.studies import campaign_files, synthetic

SQUEAL = Path(sys.executable).with_name("squeal")
TZ = "Australia/Adelaide"
TARGETS_S = {"compare": 10.0, "check-speed": 30.0, "chapter likelihood": 30.0}


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, capture_output=True, text=True, check=True)
    return time.perf_counter() - start


def median_time(command: list[str], repeat: int) -> float:
    timed(command)  # warm-up
    return statistics.median(timed(command) for _ in range(repeat))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--years", type=float, default=3.0)
    parser.add_argument("--chapter", action="store_true", help="also time the chapter")
    args = parser.parse_args(argv)
    status = 0
    with tempfile.TemporaryDirectory() as tmp:
        campaign = synthetic.simulate_campaign(seed=0, years=args.years, progress=False)
        paths = campaign_files.write_campaign(campaign, tmp, format="parquet", progress=False)
        site = ["--passes", str(paths["passes"]), "--weather", str(paths["weather"]), "--tz", TZ]
        print(f"stand-in: {len(campaign.passes):,} passes over {len(campaign.weather)} days")
        for name in ("compare", "check-speed"):
            seconds = median_time([str(SQUEAL), name, *site, "--json"], args.repeat)
            ok = seconds <= TARGETS_S[name]
            status |= not ok
            print(f"squeal {name}: {seconds:.2f} s (target {TARGETS_S[name]:.0f} s) "
                  f"{'ok' if ok else 'MISSED'}")
    if args.chapter:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from chapter_runner import execute_chapter

        start = time.perf_counter()
        execute_chapter("likelihood")
        seconds = time.perf_counter() - start
        ok = seconds <= TARGETS_S["chapter likelihood"]
        status |= not ok
        print(f"chapter likelihood: {seconds:.1f} s (target 30 s) {'ok' if ok else 'MISSED'}")
    return status


if __name__ == "__main__":
    sys.exit(main())
