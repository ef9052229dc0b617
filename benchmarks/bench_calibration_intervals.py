"""Calibration of held-out days: how often the intervals of the observed rates contain the
predicted rate, binomial (Wilson) against quasi-binomial at the fit's dispersion.

For each SYNTHETIC site of :func:`squeal.studies.network.simulate_network_days` (seeds 0, 1, ...; 12
site designs each), the days before :func:`squeal.stats.rivals.default_holdout_from` (the first
two thirds) are fitted by maximum likelihood, the later days are grouped by predicted P
(:func:`squeal.stats.diagnostics.calibration_table`, 10 groups) and each group's 95 % interval
of the observed rate is checked against the group's predicted rate: once with the binomial
interval, once quasi-binomial at the fit's Pearson dispersion phi (what ``squeal fit --plot`` and
``squeal report`` draw). A calibrated model and honest intervals would contain it in 95 % of
groups; the predicted rate's own estimation error and the days' serial correlation (groups are
of similar P, not of consecutive days) are not in either interval.

    .venv/bin/python benchmarks/bench_calibration_intervals.py --seeds 8 \
        [--results benchmarks/results/calibration_intervals.csv]

Deterministic: the same arguments give the same table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from squeal.stats import diagnostics, fitting, rivals
from squeal.studies import network


def site_rows(seed: int, years: float) -> list[dict]:
    rows = []
    for site, v in network.simulate_network_days(n_sites=12, seed=seed, years=years).items():
        days, kappa = v["days"], v["truth"]["kappa"]
        fit, _, _, test = fitting.fit_with_holdout(
            days, kappa, rivals.default_holdout_from(days), method="mle")
        p = diagnostics.fit_probability(fit, test)
        for kind, phi in (("binomial", 1.0), ("quasi-binomial", fit.dispersion)):
            t = diagnostics.calibration_table(test, p, dispersion=phi)
            inside = (t["ci_lo"] <= t["p_predicted"]) & (t["p_predicted"] <= t["ci_hi"])
            rows.append({"seed": seed, "site": site, "years": years, "interval": kind,
                         "dispersion": fit.dispersion, "n_groups": len(t),
                         "n_inside": int(inside.sum())})
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=8, help="networks of 12 sites (seeds 0..N-1)")
    p.add_argument("--years", type=float, default=2.0)
    p.add_argument("--results", type=Path, help="write the table here (CSV)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    table = pd.DataFrame([r for s in range(args.seeds) for r in site_rows(s, args.years)])
    summary = table.groupby("interval")[["n_inside", "n_groups"]].sum()
    for kind, row in summary.iterrows():
        print(f"{kind}: {row.n_inside} of {row.n_groups} groups contain the predicted rate "
              f"({100 * row.n_inside / row.n_groups:.1f} %)")
    print(f"dispersion of the fits: median {table['dispersion'].median():.2f}, "
          f"{table['dispersion'].min():.2f}-{table['dispersion'].max():.2f}; "
          f"{time.perf_counter() - t0:.1f} s")
    if args.results:
        table.to_csv(args.results, index=False, float_format="%.6g")
    return 0


if __name__ == "__main__":
    sys.exit(main())
