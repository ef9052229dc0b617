"""The ``squeal`` command.

Subcommands:

- ``squeal predict`` -- mu and P(squeal per axle pass) at given relative humidities from the
  paper's published model (eqs 14-16);
- ``squeal days`` -- the per-day table (passes, squeal events, mean RH) of a site's own wayside
  and weather files, with the accounting of every row read;
- ``squeal fit`` -- the paper's Figure 7 analysis on a site's own files: humidity bins, fitted
  alpha and beta of eq (16), R^2 two ways, log-likelihood, AIC, dispersion and (with
  ``--holdout-from``) the score of held-out days;
- ``squeal compare`` -- rival models of the daily counts (constant, probit, logistic, curvature,
  beta-binomial beside the paper's) by likelihood, AIC, holdout gain and bin R^2;
- ``squeal check-speed`` -- the complex model's speed threshold V*(H) tested on per-pass speeds;
- ``squeal report`` -- all of the above on a site's (or a network's) files as one
  self-contained HTML file (and a PDF), from a notebook executed with papermill;
- ``squeal simulate`` -- a SYNTHETIC stand-in campaign (passes + weather) from a seed.

Every user error (bad argument, bad file) is a :class:`squeal.errors.SquealError`; ``main``
prints it as one line on stderr, ``squeal: error: ...``, and returns exit status 2, never a
traceback. Each subcommand lives in its own module (:mod:`squeal.cli.predict`, ``days``,
``fit``, ``compare``, ``check_speed``, ``simulate``; the network options of days, fit and
simulate in :mod:`squeal.cli.sites`) with a function ``add_<name>`` that adds its parser and
sets ``func``; ``build_parser`` calls each of them once. The options several subcommands share
and their up-front checks are in :mod:`squeal.cli.options`, what they print besides result
objects in :mod:`squeal.cli.output`. The command parses, calls the library and prints.
"""

from __future__ import annotations

import argparse
import sys

from squeal import __version__
from squeal.cli import check_speed, compare, days, fit, predict, report, simulate
from squeal.errors import SquealError


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, like every other user error
        raise SquealError(f"{self.prog.removeprefix('squeal').strip() or 'usage'}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog="squeal",
        description="Probabilistic prediction of wheel squeal under humidity variation.",
    )
    parser.add_argument("--version", action="version", version=f"squeal {__version__}")
    subparsers = parser.add_subparsers(dest="command", parser_class=_ArgumentParser)
    predict.add_predict(subparsers)
    fit.add_fit(subparsers)
    compare.add_compare(subparsers)
    check_speed.add_check_speed(subparsers)
    days.add_days(subparsers)
    report.add_report(subparsers)
    simulate.add_simulate(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``squeal`` command; returns the exit status."""
    from squeal.io.safeio import Interrupted, handle_signals

    try:
        with handle_signals():
            parser = build_parser()
            args = parser.parse_args(argv)
            if args.command is None:  # bare ``squeal``: the usage and the commands, exit 2
                parser.print_help(sys.stderr)
                return 2
            return args.func(args)
    except SquealError as err:  # one line, whatever a library's message held
        print("squeal: error: " + " ".join(str(err).splitlines()), file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as err:  # a file system refusal not met by a check: still one line
        where = f"{err.filename}: " if err.filename else ""
        print(f"squeal: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except (Interrupted, KeyboardInterrupt) as err:
        print("squeal: interrupted", file=sys.stderr)
        return err.exit_status if isinstance(err, Interrupted) else 130


if __name__ == "__main__":
    sys.exit(main())
