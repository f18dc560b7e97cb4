"""Subcommands of the ``analysis`` wing (registered into ``tart`` by :mod:`tart.cli`)."""

from __future__ import annotations

import argparse
import time


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this wing's subcommands to the ``tart`` parser."""
    from analysis.load import SIMULATED_RULES
    from analysis.most_touched import TIE_RULES
    from analysis.sources import TOUCH_SOURCES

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
    analyze.add_argument("--touches", choices=TOUCH_SOURCES, default="prefer-video",
                         help="one touch source per trial for every touch-based number: "
                              "video-coded, live-coded, or video when a trial has it "
                              "(default: %(default)s)")
    analyze.add_argument("--simulated", choices=SIMULATED_RULES, default="include",
                         help="simulated participants: analysed apart beside the humans, "
                              "left out, or the only participants (default: %(default)s)")
    analyze.set_defaults(func=run_analyze)
    register_power(subparsers)


def _sizes(text: str) -> list[int]:
    try:
        if ":" in text:
            low, high = (int(v) for v in text.split(":", 1))
            return list(range(low, high + 1))
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give LOW:HIGH (e.g. 4:30) or a list "
                                         "(e.g. 8,10,12)") from None


def register_power(subparsers: argparse._SubParsersAction) -> None:
    """``tart power``: participants needed, by simulation."""
    power = subparsers.add_parser(
        "power", help="power vs number of participants, by simulation",
        description="By simulation: the power to detect an accuracy difference between "
                    "participants and a matched robot strategy (exact McNemar, paired t, "
                    "Wilcoxon: the report's tests) and a Jensen-Shannon difference, for each "
                    "number of participants. Writes power.csv/.md and power.png/.pdf.")
    power.add_argument("--participants", default="4:30", type=_sizes,
                       help="study sizes: LOW:HIGH or a list (default: 4:30)")
    power.add_argument("--trials", type=int, default=32, help="trials per participant")
    power.add_argument("--humans", type=float, default=0.669,
                       help="participants' mean accuracy (default: the paper's 0.669)")
    power.add_argument("--humans-sd", type=float, default=0.1693,
                       help="SD of participants' accuracies (default: the paper's 0.1693)")
    power.add_argument("--robot", type=float, default=0.90,
                       help="the strategy's mean accuracy (default: Variance's 0.90)")
    power.add_argument("--robot-sd", type=float, default=0.0,
                       help="SD of the matched runs' accuracies beyond chance (default: 0)")
    power.add_argument("--js-difference", type=float, default=0.05,
                       help="JS difference to detect (distance to the strategy minus "
                            "distance to the other participants; default: %(default)s)")
    power.add_argument("--js-sd", type=float, default=0.05,
                       help="SD of that difference across participants (default: %(default)s)")
    power.add_argument("--alpha", type=float, default=0.05)
    power.add_argument("--sims", type=int, default=2000,
                       help="simulated studies per size (default: %(default)s)")
    power.add_argument("--seed", type=int, default=0)
    power.add_argument("--out", default=None, metavar="DIR",
                       help="write power.csv, power.md and the figure power.png/.pdf here")
    power.set_defaults(func=run_power)


def run_power(args: argparse.Namespace) -> int:
    from pathlib import Path

    from analysis.power import power_accuracy, power_js, power_table
    from analysis.tables import to_csv, to_markdown
    from protocols import atomic_write_text

    start = time.perf_counter()
    accuracy = power_accuracy(args.participants, args.humans, args.robot, args.humans_sd,
                              args.robot_sd, args.trials, args.alpha, args.sims, args.seed)
    js = power_js(args.participants, args.js_difference, args.js_sd, args.alpha, args.sims,
                  args.seed)
    import pandas as pd

    power = pd.concat([accuracy, js], ignore_index=True)
    table = power_table(power)
    header = (f"Power (share of {args.sims} simulated studies with p < {args.alpha}; ± = "
              f"Monte-Carlo SE). Accuracy: participants {args.humans:.3f} (SD "
              f"{args.humans_sd}) vs robot {args.robot:.3f} (SD {args.robot_sd}), "
              f"{args.trials} matched trials each; JS: difference {args.js_difference} "
              f"(SD {args.js_sd}).")
    markdown = f"{header}\n\n{to_markdown(table, True)}"
    print(markdown)
    if args.out:
        from analysis.figures import power_figure, save_figure

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "power.csv", to_csv(power))
        atomic_write_text(out / "power.md", markdown)
        save_figure(power_figure(power, args.alpha), out / "power")
        print(f"wrote {out / 'power.csv'}, power.md, power.png, power.pdf")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


def run_analyze(args: argparse.Namespace) -> int:
    from analysis.report import analyze

    start = time.perf_counter()
    path = analyze(args.data_dir, args.out, figures=not args.no_figures, tie=args.tie_rule,
                   configuration=args.configuration,
                   js_exclude=() if args.js_include_yoto else ("yoto",),
                   touches=args.touches, simulated=args.simulated)
    print(f"report: {path} ({time.perf_counter() - start:.1f} s)")
    return 0
