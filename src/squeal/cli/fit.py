"""``squeal fit``: the paper's Figure 7 analysis on a site's own files
(:func:`squeal.analysis.site.analyse_site`)."""

from __future__ import annotations

from squeal.cli import options, output, sites
from squeal.stats.jackknife import CONFIDENCE


def add_fit(subparsers) -> None:
    p = subparsers.add_parser(
        "fit",
        help="fit the complex model to your site's passes and weather (the paper's Figure 7)",
        description=(
            "Read axle passes and weather (as 'squeal days' does, with the same checks), bin the "
            "daily squeal fraction by the day's mean relative humidity, and fit alpha and beta "
            "of P(H) = 1/2[1 + erf(alpha + beta mu(H) - kappa)], mu(H) = mu0 + mu1 H (eq 14), "
            "kappa = mean(speed)/(sqrt2 sd(speed)) over the used passes (eq 15). Prints the "
            f"bins, the estimates with {100 * CONFIDENCE:g} % confidence intervals (a "
            "delete-one-block jackknife, "
            "blocks as long as the day residuals' persistence needs, when the data span 6 "
            f"months or more), a joint {100 * CONFIDENCE:g} % region of (alpha, beta) and R^2 "
            "two ways."
        ),
    )
    options.add_site_input_arguments(p)
    options.add_network_arguments(p)
    options.add_bin_width_argument(p)
    p.add_argument("--method", choices=("bins", "mle", "passes"), default="bins",
                   help="bins: least squares of the bin means (the paper's); mle: binomial "
                        "probit maximum likelihood on the daily counts; passes: the speed "
                        "threshold V*(H) = sqrt2 sigma_V (alpha + beta mu(H)) fitted to each "
                        "pass's speed (one site's file; blocks of days, trains kept whole) "
                        "(default: %(default)s)")
    options.add_mu_line_arguments(p)
    options.add_interval_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FIG.png", help="write a Figure-7-style plot to this file "
                   "(with --holdout-from, beside it the calibration of the held-out days; "
                   "with --by site, one panel per site and the pooled beta)")
    options.add_holdout_argument(p)
    p.set_defaults(func=run_fit)


def analyse_site(args, methods, holdout_from=None):
    """:func:`squeal.analysis.site.analyse_site` of one site's files with this run's input and
    fit options (``squeal fit``, ``squeal report``), by each of ``methods``."""
    from squeal.analysis import site

    return site.analyse_site(options.passes_input(args), args.weather, methods=methods,
                             tz=args.tz, lenient=args.lenient, rejects_path=args.rejects,
                             bin_width_percent=args.bin_width, mu_intercept=args.mu0,
                             mu_slope_per_rh_percent=args.mu1, holdout_from=holdout_from,
                             max_speed_kmh=args.max_speed_kmh, interval=args.interval,
                             reading=options.reading(args))


def run_fit(args) -> int:
    if args.method == "passes":
        return run_fit_passes(args)
    if options.network_mode(args):
        return sites.run_fit_network(args)
    result = analyse_site(args, (args.method,), args.holdout_from)[args.method]
    if args.plot:
        output.write_fit_plot(result, args.plot, output.site_name(args.passes),
                              synthetic=output.is_simulated(options.passes_input(args)))
    print(result.to_json() if args.json else result.summary())
    return 0


def run_fit_passes(args) -> int:
    """``squeal fit --method passes``: :func:`squeal.analysis.sitepasses.fit_site_passes` on
    one site."""
    from squeal.analysis import sitepasses

    fit, account = sitepasses.fit_site_passes(
        args.passes, args.weather, tz=args.tz, lenient=args.lenient, rejects_path=args.rejects,
        max_speed_kmh=args.max_speed_kmh, mu_intercept=args.mu0,
        mu_slope_per_rh_percent=args.mu1, interval=args.interval,
        reading=options.reading(args))
    if args.json:
        out = fit.as_dict()
        out.update(account)
        output.print_report(True, out, [], False)
    else:
        print(f"passes read: {account['n_passes_read']:,}; on days without weather: "
              f"{account['n_passes_without_weather']:,}")
        print(fit.summary())
    return 0
