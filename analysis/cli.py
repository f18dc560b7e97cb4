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


def register_power(subparsers: argparse._SubParsersAction) -> None:
    """``tart power``: participants needed, by simulation.

    Every option maps onto a field of :class:`analysis.power_settings.PowerSettings`
    (``--humans-sd`` is ``humans_sd``), which holds its default and its check:
    the parser keeps the text as given, and the model validates all of it
    before any work.
    """
    from analysis.power_settings import PowerSettings

    power = subparsers.add_parser(
        "power", help="power vs number of participants, by simulation",
        description="By simulation: the power to detect an accuracy difference between "
                    "participants and a matched robot strategy (the report's tests, each "
                    "with the participant as its unit: the mixed model with --tests mixed, "
                    "paired t, Wilcoxon, McNemar for clustered pairs) and a Jensen-Shannon "
                    "difference, for each number of participants, and each test's type I "
                    "error (its rejection rate when the robot is as accurate as the "
                    "participants). Writes power.csv/.md and power.png/.pdf. "
                    "Defaults: the paper's human study (participants 66.88 % ± 16.93 %, "
                    "32 trials) against Variance's 90.00 %.")
    metavars = {"participants": "SIZES", "out": "DIR", "trials": "N", "sims": "N",
                "seed": "N"}
    for name, field in PowerSettings.model_fields.items():
        default = field.default
        if name == "participants":
            default = f"{default[0]}:{default[-1]}"
        elif name == "tests":
            default = ",".join(default)
        shown = "" if default is None else f" (default: {default})"
        power.add_argument(f"--{name.replace('_', '-')}", default=None,
                           metavar=metavars.get(name, "X"),
                           help=f"{field.description}{shown}".replace("%", "%%"))
    power.set_defaults(func=run_power)


def run_power(args: argparse.Namespace) -> int:
    from analysis.power_settings import PowerSettings

    settings = PowerSettings.from_options(  # every option checked before any work
        {name: getattr(args, name) for name in PowerSettings.model_fields})

    from analysis.power import power_study, power_table
    from analysis.report.tables import to_csv, to_markdown
    from protocols import atomic_write_text

    start = time.perf_counter()
    power = power_study(settings)
    table = power_table(power)
    s = settings
    header = (f"Power (share of {s.sims} simulated studies with p < {s.alpha}; ± = "
              f"Monte-Carlo SE) and, in the columns marked α, the type I error (the same "
              f"share when there is no difference: the robot at {s.humans:.3f}, a JS "
              f"difference of 0). Accuracy: participants {s.humans:.3f} (SD "
              f"{s.humans_sd}) vs robot {s.robot:.3f} (SD {s.robot_sd}), "
              f"{s.trials} matched trials each"
              + (f", layouts' logit difficulty SD {s.layout_sd}" if s.layout_sd else "")
              + f"; JS: difference {s.js_difference} (SD {s.js_sd}). Every test counts a "
              "participant once"
              + ("." if "mixed" in s.tests else "; the report's primary test, the mixed "
                 "model, with --tests mixed,ttest,wilcoxon,mcnemar (it fits each study)."))
    markdown = f"{header}\n\n{to_markdown(table, True)}"
    print(markdown)
    if s.out:
        from analysis.figures import power_figure, save_figure

        s.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(s.out / "power.csv", to_csv(power))
        atomic_write_text(s.out / "power.md", markdown)
        save_figure(power_figure(power, s.alpha), s.out / "power")
        print(f"wrote {s.out / 'power.csv'}, power.md, power.png, power.pdf")
    print(f"({time.perf_counter() - start:.1f} s)")
    return 0


def run_analyze(args: argparse.Namespace) -> int:
    """``tart analyze``: the options as :func:`analysis.analyze` takes them."""
    from analysis import analyze

    start = time.perf_counter()
    path = analyze(args.data_dir, args.out, figures=not args.no_figures,
                   simulated=args.simulated, tie=args.tie_rule,
                   configuration=args.configuration,
                   js_exclude=() if args.js_include_yoto else ("yoto",), touches=args.touches)
    print(f"report: {path} ({time.perf_counter() - start:.1f} s)")
    return 0
