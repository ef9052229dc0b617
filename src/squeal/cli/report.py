"""``squeal report``: the paper's analysis of a site's (or a network's) files as one
self-contained HTML file, and with ``--pdf`` a PDF (:mod:`squeal.report`)."""

from __future__ import annotations

import sys
from pathlib import Path

from squeal.cli import options
from squeal.errors import SquealError

#: Suffixes ``--out`` may have (the page is HTML; ``--pdf`` writes the same name as .pdf).
HTML_SUFFIXES = (".html", ".htm")


def add_report(subparsers) -> None:
    p = subparsers.add_parser(
        "report",
        help="the paper's analysis of your site's (or network's) files as one HTML file",
        description=(
            "Read passes and weather as 'squeal fit' does (the same options and checks) and "
            "write one self-contained HTML file (figures embedded, no link to anything else; "
            "it opens offline): the per-day table and the account of every row read, the "
            "Figure 7 analogue of each site, the bins and maximum-likelihood fits of eq (16) "
            "with their intervals and dispersion, the rival models ('squeal compare'), the "
            "speed threshold checked pass by pass ('squeal check-speed', one site's files) and "
            "the calibration of held-out days; with --by site one section per site and the "
            "pooled model. The report is a notebook executed with papermill."
        ),
    )
    options.add_site_input_arguments(p)
    options.add_network_arguments(p)
    options.add_bin_width_argument(p)
    options.add_mu_line_arguments(p)
    options.add_interval_argument(p)
    options.add_holdout_argument(p)
    p.add_argument("--title", required=True, help="the report's title")
    p.add_argument("--out", required=True, metavar="REPORT.html",
                   help="the HTML file to write")
    p.add_argument("--pdf", action="store_true",
                   help="also write REPORT.pdf beside it, printed by Chromium "
                        "(/usr/bin/chromium)")
    p.set_defaults(func=run_report)
    record_words(p)


def record_words(parser) -> None:
    """Keep the words the subcommand was given as ``args.report_argv``: the report notebook
    parses them again with this same parser, so it has the same options, whatever they are
    (:func:`squeal.report.contents.parse`)."""
    parse = parser.parse_known_args

    def parse_known_args(args=None, namespace=None):
        parsed, extras = parse(args, namespace)
        parsed.report_argv = [str(a) for a in (args or [])]
        return parsed, extras

    parser.parse_known_args = parse_known_args


def pdf_path(out: str) -> Path:
    return Path(out).with_suffix(".pdf")


def check_report_options(args) -> None:
    """The report's own checks before anything is read (:mod:`squeal.cli.validate` makes
    those it shares with ``squeal fit``)."""
    if not args.title.strip():
        raise SquealError("report: --title must not be empty")
    if Path(args.out).suffix.lower() not in HTML_SUFFIXES:
        raise SquealError(f"report: --out {args.out}: name the report with .html")
    if args.pdf:
        from squeal.report import pdf

        pdf.check_printer()


def report_outputs(args) -> list[tuple[str, object]]:
    """The report's files besides ``--rejects`` (``(option, path)``)."""
    return [("--out", args.out)] + ([("--pdf", str(pdf_path(args.out)))] if args.pdf else [])


def run_report(args) -> int:
    from squeal import report
    from squeal.io import safeio

    # the notebook's kernel writes --rejects where this run commits it from, with the report
    staged = {str(args.rejects): str(safeio.staged_path(args.rejects))} if args.rejects else {}
    notebook = report.execute(args.report_argv, progress=sys.stderr.isatty(), staged=staged)
    report.write_html(notebook, args.title.strip(), args.out)
    print(args.out)
    if args.pdf:
        from squeal.report import pdf

        pdf.print_pdf(args.out, pdf_path(args.out))
        print(pdf_path(args.out))
    return 0
