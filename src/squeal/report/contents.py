"""What ``squeal report`` shows, made by the library's own calls; the report notebook
(``template.md``) calls these functions and displays what they return.

``args`` is the parsed command line of ``squeal report`` (:func:`parse`, from the words the
command was given), and every number comes from the call the other commands make with the same
options: a site is read and fitted by :func:`squeal.cli.fit.analyse_site` (what ``squeal fit``
runs, :func:`squeal.analysis.site.analyse_site`), a network by
:func:`squeal.cli.sites.load_network` and :func:`squeal.cli.sites.analyse_network` (``squeal
fit --by site``), the held-out days by :func:`squeal.analysis.site.fit_day_table` (``squeal fit
--holdout-from``), the rivals by :func:`squeal.stats.rivals.compare_rivals` (``squeal
compare``), the speed check by :func:`squeal.cli.check_speed.check_site_speed`. So the report's
alpha and beta are those of ``squeal fit --json`` with the same options, to the last digit,
and an input option added to those commands reaches the report too.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import pandas as pd

from squeal import results
from squeal.analysis import site as site_analysis
from squeal.errors import SquealError
from squeal.stats import rivals

#: The fit methods the report shows side by side (``squeal fit --method``).
METHODS = ("bins", "mle")

#: Most sites one report holds (each has a section of figures and fits).
MAX_SITES = 60


def parse(argv):
    """The options of ``squeal report ARGV`` (the command's own parser)."""
    from squeal.cli import build_parser

    return build_parser().parse_args(["report", *map(str, argv)])


def fit_options(args) -> dict:
    """The fit options (``--bin-width``, ``--mu0``, ``--mu1``, ``--interval``) as keywords of
    :func:`squeal.analysis.site.fit_day_table`."""
    return {"bin_width_percent": args.bin_width, "mu_intercept": args.mu0,
            "mu_slope_per_rh_percent": args.mu1, "interval": args.interval}


def is_network(args) -> bool:
    """The network path of ``squeal fit`` (:func:`squeal.cli.options.network_mode`)."""
    from squeal.cli import options

    return options.network_mode(args)


@dataclass
class SiteSection:
    """One site's part of the report.

    ``analysis`` holds the bins and MLE fits of all days (those of ``squeal fit``);
    ``holdout`` the same fitted to the days before the first held-out day and scored on the
    days from it on (``squeal fit --holdout-from``); ``comparison`` the rivals (``squeal
    compare``); ``speed`` the pass-level speed check (``squeal check-speed``). A part that
    cannot be made says why in ``notes`` (its value None).
    """

    name: str
    analysis: site_analysis.SiteAnalysis
    synthetic: bool
    holdout: site_analysis.SiteAnalysis | None = None
    comparison: rivals.Comparison | None = None
    speed: site_analysis.SiteSpeedCheck | None = None
    notes: dict = field(default_factory=dict)

    def fit(self, method: str) -> site_analysis.SiteFit:
        return self.analysis[method]


@dataclass
class Report:
    """Everything the report shows: its sites (one for a site's files) and, for a network, the
    network's day tables and its fits by method
    (:class:`squeal.analysis.network_analysis.NetworkFit`)."""

    title: str
    args: object  # the command's options (argparse.Namespace)
    synthetic: bool
    sites: list[SiteSection]
    network: object | None = None  # squeal.io.engines.NetworkDays
    network_fits: dict | None = None  # method -> NetworkFit


def synthetic_input(args) -> bool:
    """The passes are a ``squeal simulate`` campaign (its ``truth.json`` beside them)."""
    from squeal.cli import output

    return output.is_simulated(args.passes)


def build(args) -> Report:
    """Read and fit (the long steps), as ``squeal fit`` does; the other parts of each site's
    section are added by :func:`complete_site`."""
    from squeal.cli import fit, output, sites

    synthetic, title = synthetic_input(args), args.title.strip()
    if not is_network(args):
        analysis = fit.analyse_site(args, METHODS)
        section = SiteSection(output.site_name(args.passes), analysis, synthetic)
        return Report(title, args, synthetic, [section])
    net = sites.load_network(args)
    if len(net.sites) > MAX_SITES:
        raise SquealError(f"report: {len(net.sites)} sites; a report holds at most {MAX_SITES} "
                          "(one section each): report a subset, or use 'squeal fit --by site "
                          "--json'")
    fits = {m: sites.analyse_network(args, net, m) for m in METHODS}
    sections = []
    for s in net.sites:
        per_method = {m: fits[m].site_fits.get(s) for m in METHODS}
        if any(f is None for f in per_method.values()):
            continue  # said in the network section (the fit's own reason)
        first = per_method[METHODS[0]]
        analysis = site_analysis.SiteAnalysis(
            table=first.table, fits={m: f.fit for m, f in per_method.items()},
            truth=first.truth)
        sections.append(SiteSection(s, analysis, synthetic))
    return Report(title, args, synthetic, sections, network=net, network_fits=fits)


def complete_site(section: SiteSection, args, network: bool) -> SiteSection:
    """The held-out days, the rivals and (for a site's own files) the speed check of a
    section; a part that cannot be made gets its reason in ``section.notes``."""
    table, where = section.analysis.table, section.name
    holdout_from = args.holdout_from
    try:
        if holdout_from is None:
            holdout_from = rivals.default_holdout_from(table.days)
            section.notes["holdout_default"] = True
        section.holdout = site_analysis.fit_day_table(
            table, where, METHODS, holdout_from=holdout_from, truth=section.analysis.truth,
            **fit_options(args))
    except SquealError as err:
        section.notes["holdout"] = str(err)
    try:
        kappa = site_analysis.used_passes_kappa(table, where)
        section.comparison = rivals.compare_rivals(
            table.days, kappa, holdout_from=args.holdout_from,
            bin_width_percent=args.bin_width, mu_intercept=args.mu0,
            mu_slope_per_rh_percent=args.mu1)
    except SquealError as err:
        section.notes["comparison"] = str(err)
    if network:
        section.notes["speed"] = (
            "the pass-level speed check reads one site's passes file ('squeal check-speed'); "
            "the network's passes are read as per-day counts")
        return section
    from squeal.cli import check_speed

    try:
        section.speed = check_speed.check_site_speed(args)  # the rejects are written once
    except SquealError as err:
        section.notes["speed"] = str(err)
    return section


# -- tables ---------------------------------------------------------------------------------

#: How the files were read, when the run says (``squeal.cli.options.add_reader_arguments``).
READER_OPTIONS = (("passes_format", "passes format file"),
                  ("weather_format", "weather format file"),
                  ("weather_tz", "weather's own zone (--weather-tz)"),
                  ("min_readings", "fewest readings of a day (--min-readings)"),
                  ("drop_repeats", "exact repeats dropped (--drop-repeats)"))


def options_table(args) -> results.Table:
    """The inputs and the options the report was made with."""
    shown = {
        "passes": args.passes, "weather": args.weather,
        "time zone (--tz)": args.tz or "(none: the date written in each timestamp)",
        "bad rows": "set aside (--lenient), written to " + str(args.rejects)
        if args.lenient else "stop the run (strict)",
        "humidity bins [%RH]": f"{args.bin_width:g}",
        "friction line, eq (14)": f"mu(H) = {args.mu0:g} + ({args.mu1:g}) H",
        "intervals (--interval)": args.interval,
        "first held-out day": (f"{args.holdout_from:%Y-%m-%d}" if args.holdout_from is not None
                               else "(default: after the first two thirds of the days)"),
    }
    for dest, label in READER_OPTIONS:
        value = getattr(args, dest, None)
        if value not in (None, False):
            shown[label] = "yes" if value is True else value
    if is_network(args):
        shown["sites (--by site)"] = "one section per site" if args.by else "one"
        shown["engine"] = args.engine
    frame = pd.DataFrame({"value": [", ".join(map(str, v)) if isinstance(v, (list, tuple))
                                    else str(v) for v in shown.values()]},
                         index=pd.Index(list(shown)))
    return results.Table(frame, "Inputs and options", header=False)


def rejects_table(table) -> results.Table | None:
    """Rejected rows (passes and weather) counted by the kind of their reason, the most
    frequent first (:attr:`squeal.io.daytable.DayTable.rejected_by_reason`, as ``squeal fit
    --json`` gives them); None when no row was rejected."""
    counts = table.rejected_by_reason
    if not counts:
        return None
    frame = pd.DataFrame({"rows": list(counts.values())},
                         index=pd.Index(list(counts), name="reason"))
    return results.Table(frame, f"Rejected rows by reason ({sum(counts.values()):,d} rows; "
                                "each row with its line and value is in the --rejects file)",
                         formats={"rows": ",d"})


def days_without_weather_table(table) -> results.Table | None:
    """Every day with passes but no weather, and its passes; None when there is none."""
    d = table.days_without_weather
    if d is None or len(d) == 0:
        return None
    frame = pd.DataFrame({"passes": d["n_passes"].to_numpy(int)},
                         index=pd.Index([f"{x:%Y-%m-%d}" for x in d["date"]], name="day"))
    return results.Table(frame, f"Days with passes but without weather ({len(d):,d} days, "
                                f"{int(d['n_passes'].sum()):,d} passes, not used)",
                         formats={"passes": ",d"})


def estimates_table(analysis: site_analysis.SiteAnalysis) -> results.Table:
    """The bins and MLE fits side by side: estimates, standard errors, intervals, their
    correlation, R^2 and dispersion (:meth:`squeal.analysis.site.SiteAnalysis.estimates`)."""
    est = analysis.estimates()
    level = f"{100 * next(iter(analysis.fits.values())).confidence:g} %"
    rows = {}
    for m, r in est.iterrows():
        f = analysis.fits[m]
        rows[m] = {"alpha": r["alpha"], "std err α": r["alpha_se"],
                   f"{level} CI of α": _interval(r["alpha_lo"], r["alpha_hi"]),
                   "beta": r["beta"], "std err β": r["beta_se"],
                   f"{level} CI of β": _interval(r["beta_lo"], r["beta_hi"]),
                   "corr(α, β)": r["corr_alpha_beta"], "R² (bins)": r["r2_pearson"],
                   "dispersion": r["dispersion"], "log-lik": f.log_likelihood}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "method"
    how = "; ".join(f"{m}: {f.se_method}" for m, f in analysis.fits.items())
    return results.Table(frame, "Fits of eq (16): least squares of the bin means (bins, the "
                                "paper's) and binomial probit maximum likelihood (mle); "
                                f"intervals from {how}",
                         formats={"alpha": ".4f", "std err α": ".4f", "beta": ".4f",
                                  "std err β": ".4f", "corr(α, β)": ".3f", "R² (bins)": ".4f",
                                  "dispersion": ".3f", "log-lik": ".2f"})


def exact_table(fits: dict) -> results.Table:
    """alpha and beta of each method as ``squeal fit --json`` prints them (every digit)."""
    frame = pd.DataFrame({"alpha": [json.dumps(f.alpha) for f in fits.values()],
                          "beta": [json.dumps(f.beta) for f in fits.values()]},
                         index=pd.Index(list(fits), name="method"))
    return results.Table(frame, "alpha and beta as 'squeal fit --json' prints them")


def holdout_table(holdout: site_analysis.SiteAnalysis) -> results.Table:
    """Each method's score of the held-out days (:data:`squeal.analysis.site.HOLDOUT_FIELDS`)."""
    rows = {m: {f.heading.strip(): f.text(holdout[m].holdout)
                for f in site_analysis.HOLDOUT_FIELDS} for m in holdout.methods}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "method"
    return results.Table(frame, "Held-out days: log-likelihood under the fit of the days "
                                "before, beside the training days' constant rate")


def _interval(lo, hi) -> str:
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "-"
    return f"[{lo:.4f}, {hi:.4f}]"


def glued_estimates(report: Report) -> dict:
    """Site -> method -> {"alpha", "beta"} (the values the report shows)."""
    return {s.name: {m: {"alpha": s.fit(m).fit.alpha, "beta": s.fit(m).fit.beta}
                     for m in METHODS} for s in report.sites}
