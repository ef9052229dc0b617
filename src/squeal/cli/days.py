"""``squeal days``: the per-day table of a site's own passes and weather, with the account of
every row read."""

from __future__ import annotations

import sys

from squeal.cli import options, output, sites
from squeal.cli.parser import typed
from squeal.errors import SquealError


def add_days(subparsers) -> None:
    p = subparsers.add_parser(
        "days",
        help="per-day table of passes, squeal events and mean humidity from your own files",
        description=(
            "Read axle passes (CSV or Parquet: timestamp, speed_kmh, squeal) and weather "
            "(date + rh_percent, timestamp + rh_percent, or BoM Daily Weather Observations / "
            "half-hourly AWS files), check every row, group the passes by local calendar day "
            "and join each day's mean relative humidity. Writes date, n_passes, n_squeal, "
            "rh_percent, mean_speed_kmh as CSV (to --out, else to stdout) and prints the "
            "accounting of every row read to stderr."
        ),
    )
    options.add_site_input_arguments(p)
    options.add_network_arguments(p)
    p.add_argument("--out", metavar="days.csv",
                   help="write the per-day table here (format by the name: "
                        f"{', '.join(options.OUTPUT_SUFFIXES)}); default: CSV on stdout")
    add_rail_arguments(p)
    p.set_defaults(func=run_days)


def add_rail_arguments(p) -> None:
    """``squeal days --rh-at rail`` and its rail-temperature assumption."""
    p.add_argument("--rh-at", choices=("air", "rail"), default="air",
                   help="air: the weather's RH (as the paper); rail: the RH at the rail surface "
                        "from each half-hourly observation's air temperature and RH, for a rail "
                        "temperature you assume: --rail-offset-c, or --rail-day-excess-c with "
                        "--rail-night-deficit-c (BoM half-hourly files only; "
                        "default: %(default)s)")
    p.add_argument("--rail-offset-c", type=options.finite_float, metavar="DEGC",
                   help="with --rh-at rail: rail temperature minus air temperature [degC] at "
                        "every hour, your assumption (e.g. 10 for a sunlit rail); no default")
    p.add_argument("--rail-day-excess-c", type=options.finite_float, metavar="DEGC",
                   help="with --rh-at rail: rail minus air temperature at midday [degC]; the "
                        "offset follows the sun from sunrise to sunset "
                        "(squeal.physics.railtemperature); your assumption, no default")
    p.add_argument("--rail-night-deficit-c", type=options.finite_float, metavar="DEGC",
                   help="with --rail-day-excess-c: air minus rail temperature at night [degC] "
                        "(positive: a rail colder than the air); your assumption, no default")
    p.add_argument("--rail-sun-hours", type=options.finite_float, nargs=2, default=(6.0, 18.0),
                   metavar=("RISE", "SET"),
                   help="with --rail-day-excess-c: local clock hours of sunrise and sunset "
                        "(an assumption; default: 6 18)")


def rail_temperature_assumption(args):
    """The rail-temperature assumption of ``squeal days --rh-at rail`` (None for air); which
    options combine is :mod:`squeal.cli.validate`'s, the values' ranges are checked here."""
    from squeal.physics.railtemperature import RailTemperatureAssumption

    if getattr(args, "rh_at", "air") != "rail":
        return None
    offset, excess, deficit = args.rail_offset_c, args.rail_day_excess_c, args.rail_night_deficit_c
    sun = tuple(args.rail_sun_hours)
    for name, value in (("--rail-offset-c", offset), ("--rail-day-excess-c", excess),
                        ("--rail-night-deficit-c", deficit)):
        if value is not None and not -30.0 <= value <= 40.0:
            raise SquealError(f"days: {name} must be within -30 to 40 degC, got {value:g}")
    if offset is not None:
        if excess is not None or deficit is not None or typed(args, "rail_sun_hours"):
            raise SquealError("days: give --rail-offset-c, or --rail-day-excess-c with "
                              "--rail-night-deficit-c (and --rail-sun-hours), not both")
        return RailTemperatureAssumption.constant(offset)
    if excess is None or deficit is None:
        raise SquealError("days: --rh-at rail needs --rail-offset-c DEGC, or "
                          "--rail-day-excess-c DEGC with --rail-night-deficit-c DEGC (rail "
                          "minus air temperature, your assumption)")
    if not 0.0 <= sun[0] < sun[1] <= 24.0:
        raise SquealError(f"days: --rail-sun-hours needs 0 <= RISE < SET <= 24, got "
                          f"{sun[0]:g} {sun[1]:g}")
    return RailTemperatureAssumption(excess, deficit, sun[0], sun[1])


def run_days(args) -> int:
    from squeal.io import daytable

    if options.network_mode(args):
        return sites.run_days_network(args)
    passes = options.passes_input(args)
    table = daytable.load_days(passes, args.weather, tz=args.tz, lenient=args.lenient,
                               rejects_path=args.rejects, max_speed_kmh=args.max_speed_kmh,
                               rail_temperature=rail_temperature_assumption(args),
                               reading=options.reading(args))
    if table.n_passes_used == 0:
        raise SquealError(f"{passes}: no pass falls on a day with weather, so the day "
                          f"table would be empty ({table.n_passes_without_weather} valid passes "
                          f"on {table.n_days_without_weather} days without weather; "
                          f"{table.n_weather_days} weather days)")
    daytable.write_days(table.days, args.out or sys.stdout)
    if output.is_simulated(passes):
        output.say(output.SYNTHETIC_NOTE)
    output.say(table.summary())
    return 0
