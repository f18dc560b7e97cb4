"""``tart records``: the data folder as a whole (``tart records upgrade``)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    records = subparsers.add_parser("records", help="data folders: upgrade an earlier layout")
    sub = records.add_subparsers(dest="records_command", metavar="COMMAND", required=True)
    upgrade = sub.add_parser(
        "upgrade", help="move a data folder of an earlier version into the BIDS layout",
        description="Move robot runs from robot/<run>/ to derivatives/tart-robot/sub-<run>/beh/, "
                    "rewrite tables of an earlier layout (touches with onset, duration first; "
                    "column descriptions at the sidecar's top level) keeping every value and "
                    "sidecar key, and write dataset_description.json, README.md, .bidsignore "
                    "and participants.tsv. Folders of earlier versions read without it; it "
                    "makes them valid BIDS. Each file is written before its old copy is "
                    "removed: a rerun finishes an interrupted upgrade.")
    upgrade.add_argument("data", metavar="DATA", help="a data folder, or a folder of them")
    upgrade.add_argument("--dry-run", action="store_true", help="say what would change")
    upgrade.set_defaults(func=run_upgrade)


def run_upgrade(args: argparse.Namespace) -> int:
    from protocols.upgrade import upgrade_records

    plan = upgrade_records(args.data, dry_run=args.dry_run)
    verb = "would move" if args.dry_run else "moved"
    print(f"records: {verb} {len(plan.moved)} file(s) (a table with its sidecar each) to "
          "derivatives/tart-robot/; "
          f"{'would rewrite' if args.dry_run else 'rewrote'} {len(plan.rewritten)} table(s) "
          f"in the current layout; {len(plan.participants)} participant(s) in "
          "participants.tsv")
    for old, new in plan.moved:
        print(f"  {old} -> {new}")
    for path in plan.rewritten:
        print(f"  {path} (rewritten)")
    return 0
