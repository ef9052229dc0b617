"""The one check of a command line, made after parsing and before any file is read.

A run that is refused here has read nothing, written nothing and taken no time. Four kinds of
refusal, each one line (``squeal: error: COMMAND: ...``, exit status 2):

- **An option given twice** that does not accumulate (:mod:`squeal.cli.parser` refuses it as
  it parses; ``--passes``, ``--weather`` and ``--rh`` accumulate).
- **An option the chosen mode would ignore, or two that contradict each other**: the
  :class:`Rule` lists of :data:`RULES`, one per subcommand. A rule fires only for an option the
  user typed (:func:`squeal.cli.parser.given`), so an explicit value equal to the default is
  caught as well (``--rail-sun-hours 6 18`` with ``--rail-offset-c``). ``--weather-tz`` and
  ``--min-readings`` with weather files that hold one value a day (their headers say so) are
  refused too.
- **A value no run could use**: the fit options' ranges, the rail-temperature assumption,
  the format files (read as they are parsed), an output whose name gives no table format
  (``.csv``, ``.csv.gz``, ``.parquet``) or plot format, an output that is an input or cannot be
  a file (:data:`CHECKS`).
- **A result with nowhere to go**: standard output closed while the result would be printed
  there.

Every subcommand's ``--help`` lists only options it uses: the network options are added only
to ``days`` and ``fit``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from squeal.cli import options
from squeal.cli.parser import typed
from squeal.errors import SquealError


@dataclass(frozen=True)
class Rule:
    """Refuse the option ``option`` (its dest) when it was typed and ``when(args)`` holds:
    ``"COMMAND: --option SAYS"``."""

    option: str
    when: Callable
    says: str

    def check(self, args) -> None:
        flag = typed(args, self.option)
        if flag is not None and self.when(args):
            raise SquealError(f"{args.command}: {flag} {self.says}")


def _typed(*dests: str) -> Callable:
    """Whether any of ``dests`` was typed."""
    return lambda args: any(typed(args, d) is not None for d in dests)


def _not(condition: Callable) -> Callable:
    return lambda args: not condition(args)


def _by_site(args) -> bool:
    return args.by == "site"


def _passes_method(args) -> bool:
    return args.method == "passes"


def _network_folder(args) -> bool:
    """``--passes`` is one folder of ``site=<id>`` folders (a network's layout)."""
    from squeal.io.inputs import specs_of

    specs = specs_of(args.passes)
    return len(specs) == 1 and Path(specs[0]).is_dir() and any(Path(specs[0]).glob("site=*"))


LENIENT_RULES = (
    Rule("lenient", _not(_typed("rejects")), "needs --rejects PATH (where the rejected rows go)"),
    Rule("rejects", _not(_typed("lenient")), "needs --lenient"),
)
NETWORK_RULES = (
    Rule("sites", _not(_by_site), "needs --by site (it names each site's time zone)"),
    Rule("scheduler", lambda a: a.engine != "dask", "needs --engine dask"),
    Rule("workers", lambda a: a.engine != "dask", "needs --engine dask"),
    Rule("scheduler", _typed("workers"), "does not combine with --workers (give one: a running "
                                         "cluster, or local workers)"),
)
ONE_SITE_RULES = (
    Rule("passes", _network_folder, "is a folder of site=<id> folders (a network): this "
                                    "command reads one site's files (a network is for 'squeal "
                                    "days', 'squeal fit' and 'squeal report')"),
)
#: The reader options that only one site's own files take (:mod:`squeal.io.formats`).
ONE_SITE_READING = ("passes_format", "weather_format", "weather_tz", "drop_repeats")
READER_RULES = tuple(
    Rule(o, options.network_mode, "reads one site's files; it does not combine with --by "
                                  "site, --engine duckdb/dask, --sites or a folder of "
                                  "site=<id> folders: read each site's export on its own "
                                  "(a network is read from the plain layout, data/README.md "
                                  "section 3)") for o in ONE_SITE_READING)
RAIL_OPTIONS = ("rail_offset_c", "rail_day_excess_c", "rail_night_deficit_c", "rail_sun_hours")
DAYS_RULES = (
    *LENIENT_RULES, *NETWORK_RULES, *READER_RULES,
    *(Rule(o, lambda a: a.rh_at != "rail", "needs --rh-at rail") for o in RAIL_OPTIONS),
    Rule("rail_offset_c", _typed(*RAIL_OPTIONS[1:]),
         "is a constant rail offset: give --rail-offset-c, or --rail-day-excess-c with "
         "--rail-night-deficit-c (and --rail-sun-hours), not both"),
    Rule("rail_sun_hours", _not(_typed("rail_day_excess_c")),
         "needs --rail-day-excess-c (the hours shape the offset that follows the sun)"),
    Rule("rh_at", lambda a: a.rh_at == "rail" and options.network_mode(a),
         "rail reads one site's BoM half-hourly files; it does not combine with --by site, "
         "--sites, --engine duckdb/dask or a folder of site=<id> folders"),
)
FIT_RULES = (
    *LENIENT_RULES, *NETWORK_RULES, *READER_RULES,
    Rule("holdout_from", options.network_mode,
         "fits and scores one site's files; it does not combine with --by site, "
         "--engine duckdb/dask or a folder of site=<id> folders"),
    *(Rule(o, _passes_method, "is for the bins and mle fits, not --method passes")
      for o in ("plot", "holdout_from")),
    Rule("method", lambda a: _passes_method(a) and options.network_mode(a),
         "passes reads one site's passes file; --by site, --engine duckdb/dask, --sites and a "
         "folder of site=<id> folders are for the bins and mle fits"),
)
CHECK_SPEED_RULES = (
    *LENIENT_RULES, *ONE_SITE_RULES,
    Rule("alpha", _not(_typed("beta")), "needs --beta: give both --alpha and --beta, or "
                                        "neither (fitted)"),
    Rule("beta", _not(_typed("alpha")), "needs --alpha: give both --alpha and --beta, or "
                                        "neither (fitted)"),
)
SIMULATE_RULES = (
    Rule("format", lambda a: a.sites is not None and a.format != "parquet",
         "csv does not combine with --sites (a network's passes are Parquet)"),
    Rule("weather", lambda a: a.sites is not None and a.weather != "daily",
         "half-hourly does not combine with --sites (a network's weather is daily)"),
    *(Rule(o, lambda a: a.speed_per == "axle", "needs --speed-per train (a spread about "
                                               "each train's own speed)")
      for o in ("within_train_sd_kmh", "train_propensity_sd")),
)
#: Each subcommand's rules, checked in order (the first that fires is the message).
RULES: dict[str, tuple[Rule, ...]] = {
    "days": DAYS_RULES,
    "fit": FIT_RULES,
    "compare": (*LENIENT_RULES, *ONE_SITE_RULES),
    "check-speed": CHECK_SPEED_RULES,
    "simulate": SIMULATE_RULES,
    "report": (*LENIENT_RULES, *NETWORK_RULES, *READER_RULES),
    "predict": (),
}


def _site_checks(args, tables, others=(), plot: str | None = None) -> None:
    """The value checks of a run that reads a site's (or a network's) files: the fit options,
    every output (``tables`` and ``others``, ``(option, path)`` pairs) against the inputs
    (first: no input is ever written), then the formats of the table outputs and the plot by
    their names."""
    from squeal.io import safeio

    if hasattr(args, "mu1"):
        options.check_model_options(args)
    everything = [*others, *tables] + ([("--plot", plot)] if plot is not None else [])
    if hasattr(args, "by") and options.network_mode(args):
        from squeal.cli import sites

        sites.check_network_options(args, everything)
    else:
        options.check_site_outputs(args, everything)
    try:
        for label, path in tables:
            if path is not None:
                safeio.table_format(path, label)
        if plot is not None:
            from squeal.cli import output

            output.plot_format(plot)
    except SquealError as err:
        raise SquealError(f"{args.command}: {err}") from None


def _sub_daily_options(args) -> None:
    """``--weather-tz`` and ``--min-readings`` act on sub-daily readings: given for weather
    files that hold one value a day, they would be ignored (read from the files' headers
    only; a file that cannot be read is left to its reader)."""
    flags = [f for f in (typed(args, "weather_tz"), typed(args, "min_readings")) if f]
    if not flags or options.network_mode(args):
        return
    from squeal.io.inputs import expand_paths
    from squeal.io.weather import has_times

    try:
        files = expand_paths(args.weather, "weather", suffixes=None)
        if any(has_times(f, getattr(args, "weather_format", None)) for f in files):
            return
    except (SquealError, OSError):
        return
    raise SquealError(f"{args.command}: {flags[0]} acts on sub-daily readings, and the "
                      "weather files hold one value a day: drop it")


def _days_checks(args) -> None:
    from squeal.cli import days

    days.rail_temperature_assumption(args)
    _site_checks(args, [("--out", args.out), ("--rejects", args.rejects)])


def _report_checks(args) -> None:
    from squeal.cli import report

    report.check_report_options(args)
    _site_checks(args, [("--rejects", args.rejects)], report.report_outputs(args))


#: Each subcommand's value checks (after its rules).
CHECKS: dict[str, Callable] = {
    "days": _days_checks,
    "fit": lambda a: _site_checks(a, [("--rejects", a.rejects)], plot=a.plot),
    "compare": lambda a: _site_checks(a, [("--rejects", a.rejects)]),
    "check-speed": lambda a: _site_checks(a, [("--rejects", a.rejects)]),
    "report": _report_checks,
}


def prints_result(args) -> bool:
    """Whether the run's result goes to standard output: all but ``days --out FILE``, and
    ``simulate`` and ``report``, whose results are the files they write (they print only
    those files' names)."""
    if args.command in ("simulate", "report"):
        return False
    return not (args.command == "days" and args.out is not None)


def validate(args) -> None:
    """Refuse, in one line, a command line no run should start (module docstring)."""
    if sys.stdout is None and prints_result(args):
        raise SquealError(f"{args.command}: standard output is closed, so the result would go "
                          "nowhere" + (" (give --out FILE)" if args.command == "days" else ""))
    for rule in RULES.get(args.command, ()):
        rule.check(args)
    check = CHECKS.get(args.command)
    if check is not None:
        check(args)
    if hasattr(args, "min_readings"):
        _sub_daily_options(args)
