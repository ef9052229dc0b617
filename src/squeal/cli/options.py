"""The options several subcommands share, their argument types, and their up-front checks.

Every check here runs before anything is read (:mod:`squeal.cli.validate` calls them): a
refused run has touched no file. The checks of the fit options (bins, the friction line of
eq 14) and of the outputs against every input live here once.
"""

from __future__ import annotations

import argparse
import contextlib
import math

from squeal import models
from squeal.errors import SquealError


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def rh_percent(text: str) -> float:
    value = finite_float(text)
    if not 0.0 <= value <= 100.0:
        raise argparse.ArgumentTypeError(f"relative humidity must be within 0-100 %, got {text}")
    return value


def _integer_at_least(text: str, least: int, noun: str) -> int:
    """``text`` as an integer >= ``least``; ``noun`` names what it is not, if it is none."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not {noun}: {text!r}") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"must be >= {least}, got {text}")
    return value


def seed(text: str) -> int:
    return _integer_at_least(text, 0, "an integer")


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def non_negative_float(text: str) -> float:
    value = finite_float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def positive_int(text: str) -> int:
    return _integer_at_least(text, 1, "a whole number")


def iso_date(text: str):
    import pandas as pd

    try:
        if len(text) != 10:
            raise ValueError
        return pd.Timestamp.fromisoformat(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a date YYYY-MM-DD: {text!r}") from None


class _InputPathsAction(argparse.Action):
    """``--passes PATH...``: the paths as given (:class:`squeal.io.inputs.InputPaths`); the
    option accumulates, ``--passes a --passes b`` is ``--passes a b``."""

    accumulates = True  # for squeal.cli.parser: typed twice is not refused

    def __call__(self, parser, namespace, values, option_string=None):
        from squeal.io.inputs import InputPaths

        earlier = getattr(namespace, self.dest, None)
        specs = earlier.specs if isinstance(earlier, InputPaths) else ()
        setattr(namespace, self.dest, InputPaths([*specs, *values]))


def _format_file(read, text: str) -> str:
    """``text``, the path of a format file that ``read`` accepts (checked as the options are
    parsed; the value stays a path, a plain value like every other option's)."""
    try:
        read(text)
    except SquealError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def passes_format(text: str) -> str:
    from squeal.io.formats import read_passes_format

    return _format_file(read_passes_format, text)


def weather_format(text: str) -> str:
    from squeal.io.formats import read_weather_format

    return _format_file(read_weather_format, text)


def zone(text: str) -> str:
    from squeal.io.timestamps import check_time_zone

    try:
        return check_time_zone(text)
    except SquealError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def add_reader_arguments(p) -> None:
    """How a site's files are read beyond the plain layouts (:class:`squeal.io.inputs.ReadOptions`;
    data/README.md)."""
    p.add_argument("--passes-format", type=passes_format, metavar="FILE.toml",
                   help="the passes files' own column names, time layout and zone, and how "
                        "squeal is written (Yes/No values, or a level in dB and a threshold)")
    p.add_argument("--weather-format", type=weather_format, metavar="FILE.toml",
                   help="a plain weather table's own column names, time layout and zone")
    p.add_argument("--weather-tz", type=zone, metavar="ZONE",
                   help="the zone the weather's times are written in, e.g. +10:00 for a station "
                        "on standard time all year (default: --tz); the days stay --tz's")
    p.add_argument("--min-readings", type=positive_int, default=4, metavar="N",
                   help="fewest sub-daily weather readings of a day for its mean; from 4 on "
                        "they must also fall in each quarter of the day (default: %(default)s)")
    p.add_argument("--drop-repeats", action="store_true",
                   help="drop pass rows that repeat an earlier row exactly (kept by default: "
                        "two axles of one train in one second at one speed look alike)")


def reading(args):
    """The :class:`squeal.io.inputs.ReadOptions` of a run's options."""
    from squeal.io.inputs import read_options

    return read_options(vars(args))


def add_site_input_arguments(p) -> None:
    """The input options of every subcommand that reads a site's files (``days``, ``fit``,
    ``compare``, ``check-speed``, ``report``: all read through
    :func:`squeal.io.daytable.load_days`'s checks, so their errors are the same).
    ``--passes`` and ``--weather`` accumulate: ``--weather a --weather b`` is ``--weather a
    b``. The network options are :func:`add_network_arguments`', for the commands that take
    them."""
    p.add_argument("--passes", required=True, metavar="PATH", nargs="+",
                   action=_InputPathsAction,
                   help="axle passes, CSV or Parquet (timestamp, speed_kmh, squeal): files, "
                        "folders of them or patterns such as 'exports/*.csv', read as one site "
                        "in order")
    p.add_argument("--weather", required=True, nargs="+", action="extend", metavar="PATH",
                   help="weather file(s) or patterns such as 'bom/*.csv': daily, sub-daily, "
                        "or BoM formats (detected)")
    p.add_argument("--tz", type=zone, metavar="ZONE",
                   help="the site's time zone, e.g. Australia/Adelaide (days are local days)")
    p.add_argument("--lenient", action="store_true",
                   help="set malformed rows aside instead of stopping (needs --rejects)")
    p.add_argument("--rejects", metavar="PATH",
                   help="with --lenient, write the rejected rows and their reasons here "
                        f"({', '.join(OUTPUT_SUFFIXES)}, by the name)")
    p.add_argument("--max-speed-kmh", type=positive_float, default=250.0, metavar="KMH",
                   help="ceiling of a plausible axle-pass speed [km/h]: faster rows are bad "
                        "rows (default: %(default)s)")
    add_reader_arguments(p)


def passes_input(args):
    """What ``--passes`` names, as the readers take it (:class:`squeal.io.inputs.InputPaths`:
    files, folders, patterns)."""
    return args.passes


#: The table formats an output may have, chosen by its name (any case):
#: :func:`squeal.io.safeio.table_format`.
OUTPUT_SUFFIXES = (".csv", ".csv.gz", ".parquet")


def add_network_arguments(p) -> None:
    """Options of ``days`` and ``fit`` for a network of sites (:mod:`squeal.io.engines`)."""
    p.add_argument("--by", choices=("site",),
                   help="one table (days) or fit (fit) per site; --passes may then be a folder "
                        "of Parquet files below site=<id>/ folders")
    p.add_argument("--sites", metavar="sites.csv",
                   help="with --by site: site,tz, each site's time zone (--tz is the zone of "
                        "sites not listed)")
    p.add_argument("--engine", choices=("auto", "pandas", "duckdb", "dask"), default="auto",
                   help="auto: duckdb for a folder, pandas for one file (default: %(default)s)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="dask engine: the address of a running dask.distributed scheduler")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="dask engine without --scheduler: local worker processes (default 2)")


def add_mu_line_arguments(p) -> None:
    """--mu0, --mu1: the friction line mu(H) = mu0 + mu1 H of eq (14) (fit, compare,
    check-speed)."""
    p.add_argument("--mu0", type=finite_float, default=models.PAPER_MODEL.mu_intercept,
                   help="friction at 0 %% RH, eq (14) (default: %(default)s)")
    p.add_argument("--mu1", type=finite_float, default=models.PAPER_MODEL.mu_slope_per_rh_percent,
                   help="change of friction per %% RH, eq (14) (default: %(default)s)")


def add_bin_width_argument(p) -> None:
    p.add_argument("--bin-width", type=positive_float, default=10.0, metavar="PERCENT",
                   help="width of the relative-humidity bins [%%RH] (default: %(default)s)")


#: ``squeal.stats.fitting.INTERVALS`` and ``DEFAULT_INTERVAL`` (written here so that building the
#: parser does not import the statistics; a test checks they agree).
INTERVALS, DEFAULT_INTERVAL = ("block", "month", "days"), "block"


def add_interval_argument(p) -> None:
    p.add_argument("--interval", choices=INTERVALS, default=DEFAULT_INTERVAL,
                   help="how the intervals of alpha, beta are made: block (a delete-one-block "
                        "jackknife, blocks as long as the day residuals' persistence needs), "
                        "month (a delete-one-calendar-month jackknife) or days (independent "
                        "days: with --method mle quasi-binomial standard errors, the binomial "
                        "ones scaled by the Pearson dispersion; too narrow for serially "
                        "correlated days) (default: %(default)s)")


def add_holdout_argument(p) -> None:
    p.add_argument("--holdout-from", type=iso_date, metavar="YYYY-MM-DD",
                   help="fit on the days before this date and score the days from it on "
                        "(log-likelihood beside a constant rate; JSON key 'holdout')")


#: Most humidity bins a --bin-width may make over 0-100 %RH.
MAX_BINS = 200


#: Least change of friction over 0-100 %RH, |100 mu1|, for beta of eq (16) to be identifiable.
MIN_FRICTION_CHANGE = 1e-3


def check_model_options(args) -> None:
    """Up-front ranges of the fit options: at most :data:`MAX_BINS` bins over 0-100 %RH, and
    mu(H) = mu0 + mu1 H (eq 14) a friction coefficient within (0, 2) over all of 0-100 %RH that
    changes by at least :data:`MIN_FRICTION_CHANGE`."""
    command = args.command
    if args.bin_width > 100.0:
        raise SquealError(f"{command}: --bin-width must be at most 100, got {args.bin_width:g}")
    if 100.0 / args.bin_width > MAX_BINS:
        raise SquealError(f"{command}: --bin-width {args.bin_width:g} makes more than "
                          f"{MAX_BINS} bins over 0-100 %RH (use at least {100 / MAX_BINS:g})")
    if args.mu1 == 0.0:
        raise SquealError(f"{command}: --mu1 must not be 0 (friction must change with humidity)")
    ends = tuple(float(m) for m in models.friction_from_humidity([0.0, 100.0], args.mu0,
                                                                   args.mu1))
    if not all(0.0 < m < 2.0 for m in ends):
        raise SquealError(f"{command}: --mu0/--mu1 give mu = {ends[0]:g} at 0 %RH and "
                          f"{ends[1]:g} at 100 %RH; a friction coefficient must stay within "
                          "(0, 2)")
    if abs(100.0 * args.mu1) < MIN_FRICTION_CHANGE:
        raise SquealError(f"{command}: --mu1 {args.mu1:g} changes friction by less than "
                          f"{MIN_FRICTION_CHANGE:g} over 0-100 %RH: beta cannot be fitted")


def check_site_outputs(args, outputs, extra_inputs=()) -> None:
    """Before anything is read: refuse an output (``(option, path)`` pairs) that is an input
    (passes, weather, the campaign's truth.json), another output, or cannot be a file
    (:func:`squeal.io.safeio.check_outputs`), or that a later run would read as data: inside
    a ``--passes`` folder, or named by a ``--passes``/``--weather`` pattern."""
    from pathlib import Path

    from squeal.io import safeio
    from squeal.io.inputs import expand_paths, specs_of

    try:
        passes = expand_paths(args.passes)
    except SquealError:
        passes = [Path(p) for p in specs_of(args.passes)]  # the reader says what is wrong
    try:
        weather = expand_paths(args.weather, "weather", suffixes=None)
    except SquealError:
        weather = [Path(p) for p in specs_of(args.weather)]
    inputs = ([("--passes", p) for p in passes] + [("--weather", w) for w in weather]
              + [(f"--{k.replace('_', '-')}", f) for k in ("passes_format", "weather_format")
                 if (f := getattr(args, k, None)) is not None]
              + list(extra_inputs))
    for _, p in list(inputs):
        truth = Path(p).resolve().parent / "truth.json"
        if truth.is_file():
            inputs.append(("(campaign manifest)", truth))
    safeio.check_outputs(inputs, outputs)
    _refuse_outputs_a_later_run_reads(args, outputs)


def _refuse_outputs_a_later_run_reads(args, outputs) -> None:
    """An output inside a ``--passes`` folder, or that a ``--passes``/``--weather`` pattern
    names, would be read as data by the next run with the same command line (as a network's
    outputs inside its folders are refused, :func:`refuse_outputs_inside`)."""
    import fnmatch
    import os

    from squeal.io.inputs import specs_of

    for spec in specs_of(args.passes):
        refuse_outputs_inside("passes", spec, outputs)
    for option, specs in (("--passes", specs_of(args.passes)), ("--weather", args.weather)):
        for spec in specs:
            if not any(c in spec for c in "*?["):
                continue
            for label, p in outputs:
                if p is not None and fnmatch.fnmatch(os.path.normpath(p), os.path.normpath(spec)):
                    raise SquealError(f"{label} {p} matches the pattern {option} {spec}: a "
                                      "later run would read it as data; choose another name")


def check_campaign_output(args):
    """The up-front checks of ``squeal simulate`` (one site or ``--sites``): --years within one
    day to 50 years, and ``--out`` a folder where ``truth.json`` can be written. Returns the
    folder (a Path)."""
    from pathlib import Path

    from squeal.io import safeio
    from squeal.studies import synthetic

    if args.years > 50:
        raise SquealError(f"simulate: --years must be at most 50, got {args.years:g}")
    if synthetic.n_days_of_years(args.years) < 1:
        raise SquealError(f"simulate: --years {args.years:g} is less than one day")
    out = Path(args.out)
    safeio.check_output_path(out / "truth.json", "--out", create_parents=True)
    refuse_inside_network(out)
    return out


def refuse_inside_network(out) -> None:
    """A campaign written below a folder of ``site=<id>`` folders (a network's passes or
    weather) would be read as that network's data by the next ``days``/``fit``."""
    import os
    from pathlib import Path

    real = Path(os.path.realpath(out))
    for folder in real.parents:
        if folder.is_dir() and any(folder.glob("site=*/")):
            raise SquealError(f"simulate: --out {out} is inside {folder}, a folder of "
                              "site=<id> folders (a network's passes or weather), where a "
                              "later run would read it as data: choose a folder outside it")


def network_mode(args) -> bool:
    """Whether ``days``/``fit`` read through the network engines (:mod:`squeal.io.engines`):
    ``--by site``, ``--engine duckdb|dask``, ``--sites`` or a passes folder."""
    from pathlib import Path

    from squeal.io.inputs import specs_of

    specs = specs_of(args.passes)
    folder = len(specs) == 1 and Path(specs[0]).is_dir()
    return (args.by == "site" or args.engine in ("duckdb", "dask") or args.sites is not None
            or (folder and any(Path(specs[0]).glob("site=*"))))


def refuse_outputs_inside(what: str, folder, outputs) -> None:
    """An output inside the passes folder (or a weather folder) would be read as passes (or
    weather) by the next run; an output that is a hard link to a file in it would be its
    input."""
    import os
    from pathlib import Path

    if not Path(folder).is_dir():
        return
    root = os.path.realpath(folder)
    for label, p in outputs:
        if p is None:
            continue
        if os.path.realpath(p).startswith(root + os.sep):
            raise SquealError(f"{label} {p} is inside the {what} folder {folder}: choose a "
                              "file outside it")
        try:
            st = os.stat(p)
        except OSError:
            continue
        if st.st_nlink > 1:  # a hard link: compare with every file of the folder
            for dirpath, _, names in os.walk(root):
                for name in names:
                    q = os.path.join(dirpath, name)
                    with contextlib.suppress(OSError):
                        if os.path.samestat(st, os.stat(q)):
                            raise SquealError(f"{label} {p} is the input {q} (a hard link "
                                              f"into the {what} folder): refusing to "
                                              "overwrite it (choose another file name)")
