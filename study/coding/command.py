"""``tart coding import``: add video-coded touches (BORIS, ELAN, CSV) to a session's records."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_coding_parser", "run_coding_import"]


def add_coding_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add ``tart coding import`` (video-coded touches) to the ``tart`` parser."""
    coding = subparsers.add_parser(
        "coding", help="video-coded touches (BORIS, ELAN, CSV)",
        description="Touches coded after the session from its video.")
    commands = coding.add_subparsers(dest="coding_command", metavar="import", required=True)
    imp = commands.add_parser(
        "import", help="import a BORIS export, an ELAN .eaf or a plain CSV as source=video "
                       "touches",
        description="Cut a video coding into the session's trials, check it, and write its "
                    "touches (source=video) and each trial's n_touches. Live touches stay. "
                    "Nothing is written if anything is wrong.")
    imp.add_argument("file", type=Path, help="BORIS tabular or aggregated events (TSV, CSV or "
                                             "XLSX, BORIS 7-9), ELAN .eaf, or a table with "
                                             "trial, object, start, stop")
    imp.add_argument("--data", type=Path, required=True, help="data folder of the session")
    imp.add_argument("--participant", "-p", required=True, help="participant label")
    imp.add_argument("--session", "-s", default="01", help="session label (default: %(default)s)")
    imp.add_argument("--mapping", "-m", type=Path,
                     help="mapping YAML (kind: video-coding): codes -> objects 0-4, trial marker")
    imp.add_argument("--format", choices=("boris", "elan", "csv"), dest="fmt",
                     help="file format (default: from the file)")
    imp.add_argument("--trials", choices=("markers", "log"), dest="trials_from",
                     help="cut trials by the mapping's trial markers or by the session log's "
                          "trial times (default: markers when the mapping names them)")
    imp.add_argument("--offset", type=float, default=0.0,
                     help="video time (s) at which the session log began; --trials log")
    imp.add_argument("--tolerance", type=float, default=0.0,
                     help="seconds a touch may reach past a trial edge (clipped to the trial)")
    imp.add_argument("--dry-run", action="store_true", help="check and report; write nothing")
    imp.set_defaults(func=run_coding_import)


def run_coding_import(args: argparse.Namespace) -> int:
    """Import one coding file into a session's records; return the exit status."""
    from study.coding.importer import import_video_coding
    from study.coding.mapping import load_mapping

    mapping = load_mapping(args.mapping) if args.mapping else None
    result = import_video_coding(
        args.file, args.data, args.participant, args.session, mapping, fmt=args.fmt,
        offset=args.offset, trials_from=args.trials_from, tolerance=args.tolerance,
        dry_run=args.dry_run)
    print(f"{args.file}: {result.layout or result.format}, trials cut by {result.trials_from}: "
          f"{len(result.touches)} video-coded touches in {len(result.n_touches)} trials")
    print("trial  video  live")
    for trial, n in result.n_touches.items():
        print(f"{trial:>5}  {n:>5}  {result.n_live.get(trial, 0):>4}")
    if args.dry_run:
        print("dry run: nothing written")
    else:
        print(f"wrote {result.paths['touches']} and {result.paths['trials']}")
    return 0
