"""``tart demo``: the end-to-end pipeline on the embedded synthetic fabrics.

Design a study, run the robot strategies on it, analyse the records. Each
step is a wing's own function; this module only strings them together.
"""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser("demo", help="run the whole pipeline on synthetic fabrics")
    demo.add_argument("--out", default="demo-output", help="output folder (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=7)
    demo.set_defaults(func=run_demo)


def run_demo(args: argparse.Namespace) -> int:
    from study.design import write_study_design

    paths = write_study_design(
        fabrics=[f"F{i:02d}" for i in range(1, 9)], participants=1, seed=args.seed,
        out=f"{args.out}/design",
    )
    print(f"design: {len(paths)} participant file(s) under {args.out}/design")
    return 0
