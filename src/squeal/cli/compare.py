"""``squeal compare``: rival models of the daily counts (:mod:`squeal.stats.rivals`)."""

from __future__ import annotations

from squeal.cli import options, output


def add_compare(subparsers) -> None:
    p = subparsers.add_parser(
        "compare",
        help="compare rival models of the daily squeal counts by likelihood, AIC and holdout",
        description=(
            "Read passes and weather as 'squeal fit' does and fit, by maximum likelihood on the "
            "daily counts, the paper's complex model (eq 16), the same curve at the bins least "
            "squares estimate, a constant rate, a probit and a logistic in H, the complex model "
            "with the curvature term gamma/mu of the eq (16) family, and the complex model with "
            "beta-binomial (overdispersed) counts. Prints log-likelihood, AIC and QAIC "
            "differences, dispersion, holdout gain (fitted to the days before --holdout-from, "
            "default the first two thirds of the days) and bin R^2 of each, and which "
            "differences the data resolve."
        ),
    )
    options.add_site_input_arguments(p)
    options.add_bin_width_argument(p)
    options.add_mu_line_arguments(p)
    options.add_holdout_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_compare)


def run_compare(args) -> int:
    from squeal.analysis import site
    from squeal.io import daytable
    from squeal.stats import rivals

    passes = options.passes_input(args)
    table = daytable.load_days(passes, args.weather, tz=args.tz, lenient=args.lenient,
                               rejects_path=args.rejects, max_speed_kmh=args.max_speed_kmh,
                               reading=options.reading(args))
    kappa = site.used_passes_kappa(table, str(passes))
    comparison = rivals.compare_rivals(table.days, kappa, holdout_from=args.holdout_from,
                                       bin_width_percent=args.bin_width,
                                       mu_intercept=args.mu0, mu_slope_per_rh_percent=args.mu1)
    synthetic_input = output.is_simulated(passes)
    out = comparison.as_dict()
    out.update({"kappa": kappa, "synthetic_input": synthetic_input})
    output.print_report(args.json, out, [
        f"kappa = {kappa:.4f} (eq 15, from the {table.n_passes_used} used passes)",
        comparison.summary()], synthetic_input)
    return 0
