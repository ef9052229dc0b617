"""``squeal check-speed``: the complex model's speed threshold V*(H) tested on per-pass speeds
(:mod:`squeal.stats.speedthreshold`)."""

from __future__ import annotations

from squeal.cli import options, output


def add_check_speed(subparsers) -> None:
    p = subparsers.add_parser(
        "check-speed",
        help="test the complex model's speed threshold on per-pass speeds",
        description=(
            "Read passes and weather as 'squeal fit' does. Read literally, the complex model "
            "says a pass squeals only below V*(H) = sqrt2 sigma_V (alpha + beta mu(H)). Prints "
            "the share of squealing passes faster than V*(H) of their day, and a probit of "
            "squeal on speed and humidity whose threshold slope -c_H/c_V and transition width "
            "1/|c_V| the model fixes. alpha and beta: given, or fitted to the daily counts "
            "(maximum likelihood)."
        ),
    )
    options.add_site_input_arguments(p)
    p.add_argument("--alpha", type=options.finite_float, help="eq (16) alpha (default: fitted)")
    p.add_argument("--beta", type=options.finite_float, help="eq (16) beta (default: fitted)")
    options.add_mu_line_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_check_speed, bin_width=10.0)  # bins: only the mle fit's check


def check_site_speed(args, alpha=None, beta=None, rejects_path=None):
    """:func:`squeal.analysis.site.check_site_speed` of one site's files with this run's input
    options (``squeal check-speed``, ``squeal report``); alpha and beta fitted unless given."""
    from squeal.analysis import site

    return site.check_site_speed(options.passes_input(args), args.weather, tz=args.tz,
                                 lenient=args.lenient, rejects_path=rejects_path,
                                 max_speed_kmh=args.max_speed_kmh, alpha=alpha, beta=beta,
                                 mu_intercept=args.mu0, mu_slope_per_rh_percent=args.mu1,
                                 reading=options.reading(args))


def run_check_speed(args) -> int:
    result = check_site_speed(args, args.alpha, args.beta, rejects_path=args.rejects)
    synthetic_input = output.is_simulated(options.passes_input(args))
    out = result.check.as_dict()
    out.update({"alpha_beta": result.alpha_beta, "n_passes_read": result.n_passes_read,
                "n_passes_without_weather": result.n_passes_without_weather,
                "synthetic_input": synthetic_input})
    output.print_report(args.json, out, [
        f"passes read: {result.n_passes_read}; on days without weather: "
        f"{result.n_passes_without_weather}; alpha, beta {result.alpha_beta}",
        result.check.summary()], synthetic_input,
        note=output.SYNTHETIC_NOTE + " (its squeal IS V < V*: the check holds by construction)")
    return 0
