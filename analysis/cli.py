"""Subcommands of the ``analysis`` wing (registered into ``tart`` by :mod:`tart.cli`)."""

from __future__ import annotations

import argparse
import time


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this wing's subcommands to the ``tart`` parser."""
    from analysis.most_touched import TIE_RULES

    analyze = subparsers.add_parser(
        "analyze", help="tables, figures and report.html from the records under DATA_DIR",
        description="Find every record (trials, touches, rounds) under DATA_DIR and write "
                    "each table as CSV, Markdown and LaTeX, each figure as PNG and PDF, and "
                    "REPORT_DIR/report.html showing them all.")
    analyze.add_argument("data_dir", metavar="DATA_DIR", help="folder of record TSVs")
    analyze.add_argument("--out", required=True, metavar="REPORT_DIR",
                         help="report folder (replaced if it holds an earlier report)")
    analyze.add_argument("--no-figures", action="store_true",
                         help="tables and report only (faster)")
    analyze.add_argument("--tie-rule", choices=TIE_RULES, default="fractional",
                         help="most-touched object: how ties count (default: %(default)s)")
    analyze.add_argument("--configuration", default=None,
                         help="robot configuration compared with the humans (default: the "
                              "most common among matched robot trials)")
    analyze.add_argument("--js-include-yoto", action="store_true",
                         help="keep YOTO in the Jensen-Shannon comparison (the paper leaves "
                              "it out)")
    analyze.set_defaults(func=run_analyze)


def run_analyze(args: argparse.Namespace) -> int:
    from analysis.report import analyze

    start = time.perf_counter()
    path = analyze(args.data_dir, args.out, figures=not args.no_figures, tie=args.tie_rule,
                   configuration=args.configuration,
                   js_exclude=() if args.js_include_yoto else ("yoto",))
    print(f"report: {path} ({time.perf_counter() - start:.1f} s)")
    return 0
