"""The ``tart`` command line.

Each wing contributes its subcommands through a ``register(subparsers)``
function in its own ``cli`` module, so this file stays a thin switchboard.
A subcommand is an ``argparse`` parser whose ``func`` default takes the
parsed arguments and returns an exit status.

Errors a user can cause are :class:`protocols.TartError`; they are printed as
``tart: error: ...`` (one line per fault) and exit with status 2. Anything
else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from protocols import TartError, __version__


def build_parser() -> argparse.ArgumentParser:
    from analysis import cli as analysis_cli
    from robot.cli import commands as robot_cli
    from study import cli as study_cli
    from tart import pipeline, records

    parser = argparse.ArgumentParser(
        prog="tart",
        description="TART: design, run and compare human and robot fabric-recognition studies.",
    )
    parser.add_argument("--version", action="version", version=f"tart {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (study_cli, robot_cli, analysis_cli, pipeline, records):
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # the command, for provenance
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except TartError as exc:
        for line in str(exc).splitlines() or [type(exc).__name__]:
            print(f"tart: error: {line}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("tart: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
