"""``squeal predict``: mu and P(squeal per axle pass) from the paper's published model
(eqs 14-16)."""

from __future__ import annotations

import json
import math

from squeal import models
from squeal.cli import options
from squeal.errors import SquealError


def add_predict(subparsers) -> None:
    p = subparsers.add_parser(
        "predict",
        help="friction and P(squeal per axle pass) against relative humidity (eqs 14-16)",
        description=(
            "Print, for each relative humidity, the friction coefficient of eq (14) and the "
            "probability of squeal per axle pass of the paper's complex model, "
            "P = 1/2[1 + erf(alpha + beta mu - kappa)] (eqs 8, 12, 13, 16), "
            "with kappa = <V>/(sqrt2 sigma_V) (eq 15). Defaults are the paper's values."
        ),
    )
    p.add_argument("--rh", type=options.rh_percent, nargs="+", action="extend", required=True,
                   metavar="PERCENT", help="relative humidity values [%%], 0-100")
    p.add_argument("--mean-speed-kmh", type=options.positive_float,
                   default=models.PAPER_MODEL.mean_speed_kmh,
                   help="mean pass speed <V> [km/h], > 0 (default: %(default)s, the paper's)")
    p.add_argument("--sd-speed-kmh", type=options.positive_float,
                   default=models.PAPER_MODEL.sd_speed_kmh,
                   help="standard deviation of pass speed [km/h] (default: %(default)s)")
    p.add_argument("--alpha", type=options.finite_float, default=models.PAPER_MODEL.alpha,
                   help="eq (16) intercept (default: %(default)s)")
    p.add_argument("--beta", type=options.finite_float, default=models.PAPER_MODEL.beta,
                   help="eq (16) coefficient of mu (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_predict)


def run_predict(args) -> int:
    import numpy as np

    with np.errstate(all="ignore"):  # a non-finite result is refused below, in one line
        kappa = float(models.speed_ratio_kappa(args.mean_speed_kmh, args.sd_speed_kmh))
        mu = models.friction_from_humidity(args.rh)
        p = models.squeal_probability_complex(mu, args.alpha, args.beta, kappa)
    if not (math.isfinite(kappa) and all(math.isfinite(float(x)) for x in p)):
        raise SquealError(f"predict: kappa = <V>/(sqrt2 sd) = {kappa:g} from --mean-speed-kmh "
                          f"{args.mean_speed_kmh:g} and --sd-speed-kmh {args.sd_speed_kmh:g} is "
                          "not a finite number")
    if args.json:
        print(json.dumps({
            "kappa": kappa,
            "rh_percent": [float(h) for h in args.rh],
            "mu": [float(m) for m in mu],
            "p_squeal": [float(x) for x in p],
        }, allow_nan=False))
    else:
        print(f"kappa = {kappa:.4f}  (alpha = {args.alpha:g}, beta = {args.beta:g})")
        print(f"{'RH [%]':>8} {'mu [-]':>8} {'P(squeal/pass)':>15}")
        for h, m, x in zip(args.rh, mu, p, strict=True):
            print(f"{h:8.1f} {m:8.4f} {x:15.6g}")
    return 0
