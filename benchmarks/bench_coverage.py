"""Coverage study: do the fits' 95 % intervals of alpha, beta contain the target 95 % of the time?

Runs :func:`squeal.studies.coverage.network_interval_study` -- N SYNTHETIC three-year campaigns of
each
site design of ``squeal simulate --sites 3`` (its sites S01-S03), fitted by
both methods (bins, mle) with every interval kind of :func:`squeal.stats.fitting.fit_squeal_model`
(``block``: delete-one-block jackknife, blocks chosen from the residuals; ``month``: delete-one-
calendar-month jackknife; ``days``: independent days; and, for the diagnosis, ``fixed<b>``:
blocks of b days fixed in advance) -- and writes per site, method and
interval the coverage of the target (:func:`squeal.studies.recovery.closed_form_target`) for alpha,
beta, the joint region (``joint``, :mod:`squeal.stats.intervals`) and Hotelling's ellipse
(``ellipse``, for comparison), each with its Monte Carlo standard error, the median standard
error against the spread of the estimates, and the median persistence of the day residuals
(:func:`squeal.stats.jackknife.persistence`) (:func:`squeal.studies.coverage.coverage_table`).

    .venv/bin/python benchmarks/bench_coverage.py --campaigns 1000 \
        [--results benchmarks/results/coverage.csv] [--workers 2]

The campaigns are the generator's day-level version (``synthetic.simulate_days``: the same days,
RH, friction and passes as the pass-by-pass campaign, counts drawn per day), seeds 0, 1, ...
(site k from k N). Deterministic: the same arguments give the same table.

``--pooled`` runs instead the study of the POOLED fit's beta (:func:`squeal.studies.coverage.
pooled_interval_study`: N synthetic networks of the same three site designs, each fitted by
:func:`squeal.stats.pooled.fit_pooled` with the block, month and days intervals, scored against
:func:`squeal.studies.recovery.pooled_closed_form_target`;
:func:`squeal.studies.coverage.pooled_coverage_table`):

    .venv/bin/python benchmarks/bench_coverage.py --pooled --campaigns 2000 \
        --results benchmarks/results/coverage_pooled.csv
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from squeal.studies import coverage, synthetic


def _one_site(args):
    k, site, design, n_days, n_campaigns, seed, fixed = args
    print(f"site {site}: {n_campaigns} campaigns of {n_days} days, speeds per "
          f"{design.speed_per}", file=sys.stderr, flush=True)
    study = coverage.interval_study(design, n_days, n_campaigns, seed + k * n_campaigns,
                                    fixed_block_days=fixed)
    return study.assign(site=site)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--campaigns", type=int, default=200, help="campaigns per site design")
    p.add_argument("--sites", type=int, default=3)
    p.add_argument("--years", type=float, default=3.0)
    p.add_argument("--seed", type=int, default=0, help="first campaign seed")
    p.add_argument("--workers", type=int, default=1, help="processes (one site each)")
    p.add_argument("--fixed-blocks", type=int, nargs="*", default=[30, 61, 91, 182],
                   metavar="DAYS", help="also jackknives of these fixed block lengths "
                   "(the diagnosis; interval fixed<DAYS>)")
    p.add_argument("--pooled", action="store_true",
                   help="the pooled fit's beta instead (campaigns = networks)")
    p.add_argument("--speed-per", choices=synthetic.SPEED_MODES,
                   default=synthetic.CampaignDesign().speed_per,
                   help="the generator's speed mode (default: %(default)s)")
    p.add_argument("--results", type=Path,
                   help="write the coverage table as CSV (rows of other speed modes and "
                        "campaign lengths already in the file are kept)")
    args = p.parse_args(argv)
    start = time.perf_counter()
    base = synthetic.CampaignDesign(speed_per=args.speed_per)
    if args.pooled:
        return _pooled(args, start, base)
    jobs = [(k, site, design, n_days, args.campaigns, args.seed, tuple(args.fixed_blocks))
            for k, (site, (design, n_days)) in enumerate(
                coverage.site_designs(args.sites, 0, args.years, base).items())]
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            parts = list(pool.map(_one_site, jobs))
    else:
        parts = [_one_site(j) for j in jobs]
    study = pd.concat(parts, ignore_index=True)
    table = coverage.coverage_table(study)
    pooled = coverage.pooled_coverage(table)
    seconds = time.perf_counter() - start
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(table.round(4).to_string())
        print("\npooled over sites:")
        print(pooled.round(4).to_string())
    print(f"\n{len(study)} fits in {seconds:.0f} s", file=sys.stderr)
    if args.results:
        _write(args.results, table.assign(years=args.years, speed_per=args.speed_per)
               .round(5).reset_index())
    return 0


def _write(path: Path, table: pd.DataFrame) -> None:
    """``table`` into the CSV at ``path``, replacing the rows of its speed mode and length."""
    old = pd.read_csv(path) if path.exists() else None
    path.parent.mkdir(parents=True, exist_ok=True)
    coverage.merge_results(old, table).to_csv(path, index=False, lineterminator="\n")


def _pooled(args, start, base) -> int:
    study = coverage.pooled_interval_study(args.campaigns, args.sites, 0, args.years, args.seed,
                                           base=base)
    table = coverage.pooled_coverage_table(study)
    seconds = time.perf_counter() - start
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(table.round(4).to_string())
    print(f"\n{len(study)} pooled fits in {seconds:.0f} s", file=sys.stderr)
    if args.results:
        _write(args.results, table.assign(years=args.years, n_sites=args.sites,
                                          speed_per=args.speed_per).round(5).reset_index())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
