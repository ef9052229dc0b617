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
are in :mod:`squeal.cli.options`, the one check of a command line before anything is read in
:mod:`squeal.cli.validate`, the parser itself in :mod:`squeal.cli.parser`, what the commands
print besides result objects in :mod:`squeal.cli.output`. The command parses, checks, calls
the library and prints.
"""

from __future__ import annotations

import sys

from squeal import __version__
from squeal.cli import check_speed, compare, days, fit, predict, report, simulate, validate
from squeal.cli.parser import ArgumentParser
from squeal.errors import SquealError


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="squeal",
        description="Probabilistic prediction of wheel squeal under humidity variation.",
    )
    parser.add_argument("--version", action="version", version=f"squeal {__version__}")
    subparsers = parser.add_subparsers(dest="command", parser_class=ArgumentParser)
    predict.add_predict(subparsers)
    fit.add_fit(subparsers)
    compare.add_compare(subparsers)
    check_speed.add_check_speed(subparsers)
    days.add_days(subparsers)
    report.add_report(subparsers)
    simulate.add_simulate(subparsers)
    return parser


def _tell(line: str) -> None:
    """One line on standard error, if it can be written at all (closed, or on a full device:
    the exit status still says what happened)."""
    try:
        if sys.stderr is not None:
            print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


class _ResultStream:
    """Standard output during a run: a failure to write it (a full disk, a closed terminal) is
    the one-line error it is, not an anonymous ``OSError``; a broken pipe stays one."""

    def __init__(self, stream):
        self._stream = stream

    def __getattr__(self, name):
        return getattr(self._stream, name)

    def _guarded(self, method, *args):
        try:
            return method(*args)
        except BrokenPipeError:
            raise
        except OSError as err:
            reason = err.strerror or str(err)
            raise SquealError(f"cannot write the result to standard output: {reason}") from None

    def write(self, text):
        return self._guarded(self._stream.write, text)

    def flush(self):
        return self._guarded(self._stream.flush)


def _run(args) -> int:
    """The command, its outputs committed together once its result is printed and flushed
    (:func:`squeal.io.safeio.commit_together`); a reader that went away (``| head``) ends it
    as a success."""
    from squeal.io import safeio

    stdout = sys.stdout
    try:
        with safeio.commit_together():
            try:
                if stdout is not None:
                    sys.stdout = _ResultStream(stdout)
                status = args.func(args)
                if stdout is not None:
                    sys.stdout.flush()
            except BrokenPipeError:
                _stop_writing_stdout(stdout)
                status = 0
    finally:
        sys.stdout = stdout
    return status


def _stop_writing_stdout(stdout) -> None:
    """After a broken pipe: standard output to /dev/null, so no later flush fails again."""
    import os

    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, stdout.fileno())
        os.close(null)
    except (AttributeError, OSError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``squeal`` command; returns the exit status.

    Parse, refuse in one line what no run should start (:mod:`squeal.cli.validate`), run.
    Every user error is one line on standard error and status 2, a signal ``squeal:
    interrupted`` and 128 + its number; a library's warnings are folded into the error line
    of a failed run and given one line each after a successful one
    (:mod:`squeal.cli.warnings_caught`).
    """
    from squeal.cli.warnings_caught import caught_warnings
    from squeal.io.safeio import Interrupted, handle_signals

    with caught_warnings() as warned:
        try:
            with handle_signals():
                parser = build_parser()
                args = parser.parse_args(argv)
                if args.command is None:  # bare ``squeal``: the usage and the commands, exit 2
                    if sys.stderr is not None:
                        parser.print_help(sys.stderr)
                    return 2
                validate.validate(args)
                status = _run(args)
        except SquealError as err:  # one line, whatever a library's message held
            _tell("squeal: error: " + " ".join(str(err).splitlines()) + warned.folded())
            return 2
        except BrokenPipeError:
            return 0
        except OSError as err:  # a file system or stream refusal not met by a check: one line
            where = f"{err.filename}: " if err.filename else ""
            _tell(f"squeal: error: {where}{err.strerror or err}" + warned.folded())
            return 2
        except (Interrupted, KeyboardInterrupt) as err:
            _tell("squeal: interrupted")
            return err.exit_status if isinstance(err, Interrupted) else 130
    try:
        warned.report()
    except (OSError, ValueError):
        return 2
    return status


if __name__ == "__main__":
    sys.exit(main())
