"""A network of sites (``--by site``, ``--engine``, ``--sites``, ``--scheduler``,
``--workers``) for ``squeal days`` and ``squeal fit``, and ``squeal simulate --sites N``
(:mod:`squeal.io.engines`, :mod:`squeal.analysis.network_analysis`, :mod:`squeal.io.network`)."""

from __future__ import annotations

import sys

from squeal.cli import options, output
from squeal.errors import SquealError


def check_network_options(args, outputs) -> None:
    """The up-front checks of a network run's outputs (``(option, path)`` pairs) and engine
    options (:mod:`squeal.cli.validate`): no output is an input (``--sites`` too) or inside
    the passes or a weather folder, and no more local Dask workers than
    :func:`max_local_workers`."""
    from squeal.io.inputs import specs_of

    specs = specs_of(args.passes)
    if len(specs) > 1:  # the engines read one folder (or one file) as the network
        raise SquealError(f"{args.command}: --passes names {len(specs)} paths; a network is "
                          "read from one: the folder that holds its site=<id> folders, or "
                          "one file with a site column")
    extra = [("--sites", args.sites)] if args.sites else []
    options.check_site_outputs(args, outputs, extra_inputs=extra)  # the passes folder too
    for w in args.weather:
        options.refuse_outputs_inside("weather", w, outputs)
    if args.workers and args.workers > max_local_workers():
        raise SquealError(f"{args.command}: --workers {args.workers} is more than "
                          f"{max_local_workers()} local worker processes (4 per CPU); for "
                          "more, start a cluster and give --scheduler")


def load_network(args):
    """The network's day tables with this run's input options
    (:func:`squeal.io.engines.load_network_days`; ``squeal days``, ``squeal fit``, ``squeal
    report``), its options checked already (:mod:`squeal.cli.validate`)."""
    from squeal.io import engines

    passes = options.passes_input(args)
    net = engines.load_network_days(
        passes, args.weather, sites_path=args.sites, tz=args.tz, lenient=args.lenient,
        rejects_path=args.rejects, engine=args.engine, scheduler=args.scheduler,
        workers=args.workers or engines.default_workers(), max_speed_kmh=args.max_speed_kmh,
        min_readings=args.min_readings)
    if args.by != "site" and len(net.sites) != 1:
        raise SquealError(f"{passes}: the passes hold {len(net.sites)} sites "
                          f"({', '.join(list(net.sites)[:5])}...): give --by site")
    return net


def max_local_workers() -> int:
    """Most local Dask worker processes ``--workers`` may start: 4 per CPU."""
    import os

    return 4 * (os.cpu_count() or 1)


def run_days_network(args) -> int:
    from squeal.io import daytable, engines

    net = load_network(args)
    if args.by == "site":
        engines.write_site_days(net.days, args.out or sys.stdout)
        summary = net.summary()
    else:
        (table,) = net.sites.values()
        daytable.write_days(table.days, args.out or sys.stdout)
        summary = table.summary()
    if output.is_simulated(options.passes_input(args)):
        output.say(output.SYNTHETIC_NOTE)
    output.say(summary)
    return 0


def run_fit_network(args) -> int:
    from squeal.analysis import network_analysis

    net = load_network(args)
    passes = options.passes_input(args)
    synthetic_input = output.is_simulated(passes)
    if args.by != "site":
        (site, table), = net.sites.items()
        fit = network_analysis.fit_one_site(table, str(passes),
                                            **network_fit_options(args, args.method))
        if args.plot:
            output.write_fit_plot(fit, args.plot, site, synthetic=synthetic_input)
        out = fit.as_dict()
        out["synthetic_input"] = synthetic_input
        output.print_report(args.json, out, [fit.summary()], synthetic_input)
        return 0
    if args.plot:
        check_plot_sites(net)
    result = analyse_network(args, net, args.method)
    refuse_no_fit(result)
    if args.plot:
        output.write_network_plot(result, args.plot, synthetic=synthetic_input)
    out = result.as_dict()
    out["synthetic_input"] = synthetic_input
    output.print_report(args.json, out, [result.summary()], synthetic_input)
    return 0


def network_fit_options(args, method: str) -> dict:
    """This run's fit options as keywords of a network's fits
    (:func:`squeal.analysis.network_analysis.analyse_network`)."""
    return dict(method=method, bin_width_percent=args.bin_width, mu_intercept=args.mu0,
                mu_slope_per_rh_percent=args.mu1, interval=args.interval)


def analyse_network(args, net, method: str):
    """Every site of ``net`` and the pooled model fitted by ``method`` with this run's options,
    a synthetic network's generating values beside them (``squeal fit --by site``,
    ``squeal report``)."""
    from squeal.analysis import network_analysis
    from squeal.io import network

    passes = options.passes_input(args)
    synthetic_input = output.is_simulated(passes)
    truths = network.site_truths(passes) if synthetic_input else {}
    return network_analysis.analyse_network(
        net, truths=truths, pooled_truth=network.pooled_truth(passes) if synthetic_input
        else None, **network_fit_options(args, method))


def refuse_no_fit(result) -> None:
    """A network none of whose sites could be fitted has no result to print: one line with
    the first sites' reasons (a network where some sites fit reports the others' reasons)."""
    if result.site_fits:
        return
    reasons = [f"site {s}: {e}" for s, e in result.site_errors.items()]
    more = f"; {len(reasons) - 2} more" if len(reasons) > 2 else ""
    raise SquealError("fit: no site could be fitted (" + "; ".join(reasons[:2]) + more + ")")


def check_plot_sites(net) -> None:
    """``--plot`` with ``--by site`` draws a panel per site: at most
    :data:`squeal.plotting.network.MAX_PLOT_SITES` (refused before any site is fitted)."""
    from squeal.plotting.network import MAX_PLOT_SITES

    if len(net.sites) > MAX_PLOT_SITES:
        raise SquealError(f"fit: --plot draws one panel per site, at most {MAX_PLOT_SITES}; "
                          f"these passes hold {len(net.sites)} sites (use --json, or fit a "
                          "subset of the sites)")


#: Most sites ``squeal simulate --sites`` writes (a billion sites, each with its draws, was
#: killed for want of memory before it wrote anything).
MAX_SIMULATED_SITES = 1000


def add_simulate_network_arguments(p) -> None:
    p.add_argument("--sites", type=options.positive_int, metavar="N",
                   help="write a SYNTHETIC network of N sites instead (DIR/sites.csv, "
                        "DIR/passes/site=<id>/year=<yyyy>/part-0.parquet, DIR/weather.csv "
                        "with a site column, DIR/truth.json); each site has its own zone, "
                        f"traffic, alpha and beta (at most {MAX_SIMULATED_SITES} sites)")


def run_simulate_network(args) -> int:
    from squeal.io import network
    from squeal.studies import network as synthetic_network

    if args.sites > MAX_SIMULATED_SITES:
        raise SquealError(f"simulate: --sites {args.sites} is more than "
                          f"{MAX_SIMULATED_SITES} synthetic sites")
    out = options.check_campaign_output(args)  # --seed >= 0: checked by its type
    synthetic_network.simulate_network_check(out, args.force)  # refuse before simulating
    try:
        paths = synthetic_network.simulate_network(out, n_sites=args.sites, seed=args.seed,
                                                   years=args.years, force=args.force,
                                                   base=getattr(args, "design", None))
    except OSError as err:
        raise SquealError(f"{args.out}: cannot write: {err.strerror or err}") from None
    for path in paths.values():
        print(path)
    truth = network.read_truth(paths["truth"])
    output.say(f"{truth['n_passes']:,} synthetic axle passes at {args.sites:,} sites")
    return 0
