"""``squeal simulate``: a SYNTHETIC stand-in campaign (passes + weather) from a seed."""

from __future__ import annotations

from squeal.cli import options, output, sites
from squeal.errors import SquealError


def add_simulate(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="write a SYNTHETIC stand-in field campaign (passes + weather) from a seed",
        description=(
            "Simulate a synthetic wayside campaign from the paper's stated numbers and the "
            "assumptions of data/README.md (about 2100 axle passes a day, speeds 37.2 +- 14.3 "
            "km/h, squeal by the complex model with alpha 1.19, beta -1.20, friction from eq 14 "
            "plus day-to-day scatter) and write DIR/passes.parquet (or .csv), DIR/weather.csv "
            "and DIR/truth.json. The same seed gives byte-identical files. The data are "
            "synthetic, never field data."
        ),
    )
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder: new or empty (the campaign appears whole or not at all)")
    p.add_argument("--force", action="store_true",
                   help="replace an earlier campaign in DIR (never a folder of other files)")
    p.add_argument("--seed", type=options.seed, default=0,
                   help="random seed, an integer >= 0 (default: %(default)s)")
    p.add_argument("--years", type=options.positive_float, default=3.0,
                   help="length of the campaign [years] (default: %(default)s)")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet",
                   help="format of the passes file (default: %(default)s)")
    p.add_argument("--weather", choices=("daily", "half-hourly"), default="daily",
                   help="daily means, or half-hourly values with a diurnal cycle "
                        "(default: %(default)s)")
    p.add_argument("--speed-per", choices=("axle", "train"), default="axle",
                   help="train: one speed per train (drawn from the site's speed law), its "
                        "axles scattered about it by --within-train-sd-kmh; axle: every axle "
                        "pass's speed drawn on its own. Either way the speeds over passes "
                        "follow the same law (default: %(default)s)")
    p.add_argument("--within-train-sd-kmh", type=options.non_negative_float, default=2.0,
                   metavar="KMH",
                   help="with --speed-per train: the spread of a train's axle speeds about "
                        "its own [km/h] (an assumption; default: %(default)s)")
    p.add_argument("--train-propensity-sd", type=options.non_negative_float, default=0.0,
                   metavar="SD",
                   help="with --speed-per train: sd of a train's squeal propensity, a shift of "
                        "the erf argument of eq (16) shared by its axles (wheel condition; an "
                        "assumption, off by default: %(default)s)")
    sites.add_simulate_network_arguments(p)
    p.set_defaults(func=run_simulate)


def campaign_design(args):
    """The generator's design of the speed options (values it cannot use refused)."""
    from squeal.studies import speedlaw, synthetic

    try:
        design = synthetic.CampaignDesign(speed_per=args.speed_per,
                                          within_train_sd_kmh=args.within_train_sd_kmh,
                                          train_propensity_sd=args.train_propensity_sd)
        speedlaw.train_speed_scales(design)
    except ValueError as err:
        raise SquealError(f"simulate: {err}") from None
    return design


def run_simulate(args) -> int:
    from squeal.studies import campaign_files, synthetic

    args.design = campaign_design(args)
    if args.sites is not None:
        return sites.run_simulate_network(args)
    out = options.check_campaign_output(args)
    campaign_files.write_campaign_check(out, args.force)  # refuse before simulating
    campaign = synthetic.simulate_campaign(seed=args.seed, years=args.years, design=args.design)
    try:
        paths = campaign_files.write_campaign(campaign, out, format=args.format,
                                         weather=args.weather, force=args.force)
    except OSError as err:
        raise SquealError(f"{args.out}: cannot write: {err.strerror or err}") from None
    for path in paths.values():
        print(path)
    output.say(f"{len(campaign.passes):,} synthetic axle passes over "
               f"{len(campaign.weather):,} days")
    return 0
