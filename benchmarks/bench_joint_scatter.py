"""Joint-scatter study: does the jackknife's estimated correlation of (lambda, beta) scatter as
Hotelling's bound assumes?

Runs :func:`squeal.studies.joint_scatter.correlation_scatter` -- N SYNTHETIC three-year campaigns
of each
site design of ``squeal simulate --sites 3`` (seeds 0, 1, ...; site k from k N), fitted by both
methods with the default block-jackknife intervals -- and writes per site and method
:func:`squeal.studies.joint_scatter.scatter_summary`: the campaign-to-campaign standard deviation
of the
estimated correlation of lambda_hat and beta_hat against that of a Wishart matrix on the same
degrees of freedom.

    .venv/bin/python benchmarks/bench_joint_scatter.py --campaigns 300 \
        [--results benchmarks/results/joint_scatter.csv]

Deterministic: the same arguments give the same table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from squeal.stats import fitting
from squeal.studies import coverage, joint_scatter


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--campaigns", type=int, default=100, help="campaigns per site design")
    p.add_argument("--sites", type=int, default=3)
    p.add_argument("--years", type=float, default=3.0)
    p.add_argument("--seed", type=int, default=0, help="first campaign seed")
    p.add_argument("--results", type=Path, help="write the table here (CSV)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    rows = []
    designs = coverage.site_designs(args.sites, 0, args.years)
    for k, (site, (design, n_days)) in enumerate(designs.items()):
        for method in fitting.METHODS:
            study = joint_scatter.correlation_scatter(
                design, n_days, args.campaigns, args.seed + k * args.campaigns, method)
            rows.append({"site": site, "method": method, "years": args.years,
                         **joint_scatter.scatter_summary(study, seed=k)})
            print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    if args.results:
        args.results.parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.results, index=False, float_format="%.5g")
    print(f"{time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
