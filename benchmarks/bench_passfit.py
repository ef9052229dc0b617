"""Pass-level fit: bias, spread and interval coverage over SYNTHETIC per-train campaigns, and its
interval widths against the daily-count MLE fit of the same campaigns.

For each seed k = seed .. seed + K - 1 it simulates a campaign pass by pass
(:func:`squeal.studies.synthetic.simulate_campaign`, one speed per train, the design's other
values), fits it from the passes (:func:`squeal.stats.passfit.fit_passes_intervals`, each
interval kind) and from its daily counts (:func:`squeal.stats.fitting.fit_squeal_model`,
``mle``, default intervals, kappa from the passes as ``squeal fit`` takes it), and writes one
row per seed and fit with the estimates, standard errors, intervals and the targets each fit
converges to (:func:`squeal.studies.recovery.passes_target`,
:func:`squeal.studies.recovery.closed_form_target`). Scored by
:func:`squeal.studies.coverage.passes_coverage_table`.

    nice -n 10 .venv/bin/python benchmarks/bench_passfit.py --campaigns 200 \\
        --results benchmarks/results/passfit.csv --runs benchmarks/results/passfit_runs.csv

``--runs`` appends one row naming the run's machine state: the date (UTC), the commit measured,
the one-minute load average at the start and the end, the CPUs, wall and CPU time.

K is fixed before the run (200: a Monte Carlo standard error of 1.5 points at 95 %).
Deterministic: the same arguments give the same table.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from squeal.models import SQRT2
from squeal.stats import fitting, passfit, speedthreshold
from squeal.studies import coverage, recovery, synthetic


def one_campaign(seed: int, years: float, design, targets: dict) -> list[dict]:
    c = synthetic.simulate_campaign(seed, years, design=design, progress=False)
    p = c.passes
    day = speedthreshold.local_day_of_timestamps(p["timestamp"])
    rh = speedthreshold.rh_of_each_pass(day, c.weather)
    speed = p["speed_kmh"].to_numpy(float)
    start = time.perf_counter()
    fits = passfit.fit_passes_intervals(speed, p["squeal"].to_numpy(bool), day, rh,
                                        p["train_id"].to_numpy())
    seconds = time.perf_counter() - start
    rows = [_row(seed, "passes", interval, f, targets["passes"], f.block_days, seconds)
            for interval, f in fits.items()]
    kappa = float(speed.mean() / (SQRT2 * speed.std(ddof=1)))
    start = time.perf_counter()
    m = fitting.fit_squeal_model(c.days, kappa, method="mle")
    rows.append(_row(seed, "mle", m.interval, m, targets["mle"], m.block_days,
                     time.perf_counter() - start))
    return rows


def _row(seed, method, interval, f, target, block_days, seconds) -> dict:
    (a_lo, a_hi), (b_lo, b_hi) = (ci or (math.nan, math.nan) for ci in (f.alpha_ci, f.beta_ci))
    return {"seed": seed, "method": method, "interval": interval, "alpha": f.alpha,
            "beta": f.beta, "alpha_se": f.alpha_se, "beta_se": f.beta_se, "alpha_lo": a_lo,
            "alpha_hi": a_hi, "beta_lo": b_lo, "beta_hi": b_hi, "target_alpha": target[0],
            "target_beta": target[1], "groups": f.n_blocks, "block_days": block_days,
            "seconds": round(seconds, 2)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--campaigns", type=int, default=200, help="campaigns (seeds)")
    p.add_argument("--seed", type=int, default=0, help="first seed")
    p.add_argument("--years", type=float, default=3.0)
    p.add_argument("--within-train-sd-kmh", type=float, default=2.0)
    p.add_argument("--results", type=Path, help="write the per-campaign rows as CSV")
    p.add_argument("--runs", type=Path, help="append the run's machine state as a CSV row")
    args = p.parse_args(argv)
    design = dataclasses.replace(synthetic.CampaignDesign(), speed_per="train",
                                 within_train_sd_kmh=args.within_train_sd_kmh)
    n_days = synthetic.n_days_of_years(args.years, design)
    targets = {"passes": recovery.passes_target(design, n_days),
               "mle": recovery.closed_form_target(design, n_days, "mle")}
    when = time.strftime("%Y-%m-%dT%H:%MZ", time.gmtime())
    load_start, cpu_start = os.getloadavg()[0], time.process_time()
    start = time.perf_counter()
    rows = []
    for k, seed in enumerate(range(args.seed, args.seed + args.campaigns)):
        rows += one_campaign(seed, args.years, design, targets)
        if k % 10 == 9 or k == args.campaigns - 1:
            print(f"{k + 1}/{args.campaigns} campaigns, {time.perf_counter() - start:.0f} s",
                  file=sys.stderr, flush=True)
    frame = pd.DataFrame(rows).assign(
        generating_alpha=design.alpha, generating_beta=design.beta, years=args.years,
        within_train_sd_kmh=args.within_train_sd_kmh)

    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(coverage.passes_coverage_table(frame).round(4).to_string())
        print(coverage.width_ratio_summary(frame).round(3).to_string())
    if args.results:
        args.results.parent.mkdir(parents=True, exist_ok=True)
        frame.round(6).to_csv(args.results, index=False, lineterminator="\n")
    wall = time.perf_counter() - start
    if args.runs:
        run = pd.DataFrame([{
            "when_utc": when, "commit": commit(), "campaigns": args.campaigns,
            "first_seed": args.seed, "years": args.years,
            "within_train_sd_kmh": args.within_train_sd_kmh, "wall_s": round(wall, 1),
            "cpu_s": round(time.process_time() - cpu_start, 1),
            "load_1min_start": round(load_start, 1),
            "load_1min_end": round(os.getloadavg()[0], 1), "cpus": os.cpu_count(),
            "niceness": os.nice(0)}])
        args.runs.parent.mkdir(parents=True, exist_ok=True)
        run.to_csv(args.runs, mode="a", header=not args.runs.exists(), index=False,
                   lineterminator="\n")
    print(f"\n{len(frame)} fits in {wall:.0f} s", file=sys.stderr)
    return 0


def commit() -> str:
    """The measured commit (short hash; ``+dirty`` when the work tree has changes)."""
    root = Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                              capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, text=True, capture_output=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


if __name__ == "__main__":
    raise SystemExit(main())
