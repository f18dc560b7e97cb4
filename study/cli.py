"""Subcommands of the ``study`` wing (registered into ``tart`` by :mod:`tart.cli`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from protocols import TartError, load_protocol


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this wing's subcommands to the ``tart`` parser."""
    register_design(subparsers)
    register_session(subparsers)
    register_simulate(subparsers)
    register_fit(subparsers)


def register_fit(subparsers: argparse._SubParsersAction) -> None:
    """``tart fit exploration``: the exploration model fitted to each participant."""
    from study.exploration.command import add_fit_parser

    add_fit_parser(subparsers)


def register_simulate(subparsers: argparse._SubParsersAction) -> None:
    """``tart simulate participants``: model-made session records for a design."""
    simulate = subparsers.add_parser(
        "simulate", help="simulated participants (model-made session records)",
        description="Model-made stand-ins for participants, to try a study's analysis and "
                    "robot comparison before anyone is tested. Never mistaken for humans: "
                    "agent_kind = simulated, their own group in every table and figure.")
    commands = simulate.add_subparsers(dest="simulate_command", metavar="participants")
    parts = commands.add_parser(
        "participants", help="write complete session records of N simulated participants",
        description="Simulate the first N participant orders of a design with the behavioural "
                    "model of study/simulate.py (defaults from the paper's human study) and "
                    "write trials and touches records under OUT/sub-sim<label>/.")
    from study.simulate_settings import MODEL_OPTIONS, SimulateSettings, SimulationModel

    # every option is a field of SimulateSettings (or of its behavioural model), which holds
    # its default and its check: the parser keeps the text as given
    fields = {name: field for name, field in SimulateSettings.model_fields.items()
              if name != "model"}
    model_help = {"accuracy": "mean accuracy across participants (the paper's 66.88 %)",
                  "accuracy_sd": "SD of the participants' accuracies (the paper's 16.93 %)",
                  "video_share": "share of trials that also carry video-coded touches"}
    for name in ("design", "n", "seed", "out", "similarity", "prefix", "session",
                 *MODEL_OPTIONS, "force"):
        flag = f"--{name.replace('_', '-')}"
        if name == "force":
            parts.add_argument(flag, action="store_true", default=None,
                               help=fields[name].description)
            continue
        if name in MODEL_OPTIONS:
            text = model_help[name]
            default = SimulationModel.model_fields[MODEL_OPTIONS[name]].default
        else:
            text = fields[name].description
            default = fields[name].default
        required = fields[name].is_required() if name in fields else False
        shown = " (required)" if required else "" if default is None \
            else f" (default: {default})"
        metavar = {"design": "PATH", "out": "PATH", "similarity": "PATH", "n": "N",
                   "seed": "N", "prefix": "LABEL", "session": "LABEL"}.get(name, "X")
        parts.add_argument(flag, default=None, metavar=metavar,
                           help=f"{text}{shown}".replace("%", "%%"))
    parts.set_defaults(func=run_simulate_participants)
    simulate.set_defaults(func=lambda args: (simulate.print_help(), 2)[1])


def register_session(subparsers: argparse._SubParsersAction) -> None:
    """``tart session`` (the experimenter window) and ``tart coding import``."""
    from study.coding.command import add_coding_parser
    from study.session.command import add_session_parser

    add_session_parser(subparsers)
    add_coding_parser(subparsers)


def register_design(subparsers: argparse._SubParsersAction) -> None:
    design = subparsers.add_parser(
        "design",
        help="generate a counterbalanced study design (or check one)",
        description="Generate the canonical 4AFC design and one counterbalanced order per "
                    "participant, with sidecars and printable setup sheets. "
                    "`tart design check FILE...` validates existing design files.",
    )
    source = design.add_argument_group("fabrics (one of)")
    source.add_argument("--fabrics", help="comma-separated fabric ids, e.g. F01,F02,...")
    source.add_argument("--catalogue", type=Path,
                        help="fabric catalogue (TSV/CSV with a 'fabric' column, YAML, or text)")
    source.add_argument("--confusion", type=Path,
                        help="confusion matrix TSV (reference x chosen counts): choose the "
                             "--k most-confused fabrics of the catalogue")
    design.add_argument("--k", type=int, default=None, help="fabrics to choose with --confusion "
                        "(default: the protocol's, 8)")
    design.add_argument("--selection", choices=("pairwise", "per-fabric"), default="pairwise",
                        help="how --confusion ranks fabrics (default: %(default)s)")
    design.add_argument("--protocol", type=Path,
                        help="a human-study protocol YAML giving the defaults "
                             "(e.g. protocols/paper-human-study.yaml)")
    design.add_argument("--participants", type=int, default=None)
    design.add_argument("--seed", type=int, default=None)
    design.add_argument("--session", default="01", help="session label (default: %(default)s)")
    design.add_argument("--repeats", type=int, default=None,
                        help="trials per reference, a multiple of 4 (default: 4)")
    design.add_argument("--max-match-run", type=int, default=None,
                        help="at most this many consecutive trials with the same match position")
    design.add_argument("--allow-repeat-reference", action="store_true",
                        help="allow the same reference in consecutive trials")
    design.add_argument("--no-minimise-swaps", action="store_true",
                        help="do not reorder blocks to reduce fabric swaps")
    design.add_argument("--counterbalance", choices=("williams", "random"), default=None)
    design.add_argument("--out", type=Path, help="output folder")
    design.add_argument("--force", action="store_true", help="overwrite existing design files")
    design.set_defaults(func=run_design)

    commands = design.add_subparsers(dest="design_command", metavar="check")
    check = commands.add_parser("check", help="validate design.tsv files against the rules")
    check.add_argument("paths", nargs="+", type=Path, help="design.tsv files or folders")
    check.add_argument("--max-match-run", type=int, default=None)
    check.add_argument("--allow-repeat-reference", action="store_true")
    check.set_defaults(func=run_design_check)


def _fabric_set(args: argparse.Namespace, protocol) -> list[str]:
    from study.fabric_selection import read_catalogue, read_confusion, select_confused_fabrics

    given = [bool(args.fabrics), args.catalogue is not None]
    if args.confusion is not None:
        confusion = read_confusion(args.confusion)
        catalogue = read_catalogue(args.catalogue) if args.catalogue else None
        k = args.k if args.k is not None else (protocol.fabrics.k if protocol else 8)
        return select_confused_fabrics(confusion, k, catalogue, method=args.selection)
    if all(given):
        raise TartError("give --fabrics or --catalogue, not both")
    if args.fabrics:
        return [f.strip() for f in args.fabrics.split(",")]
    if args.catalogue:
        return read_catalogue(args.catalogue)
    if protocol and protocol.fabrics.ids:
        return list(protocol.fabrics.ids)
    raise TartError("no fabrics: give --fabrics, --catalogue (with --confusion to choose the "
                    "most confused) or a --protocol that lists them")


def run_design(args: argparse.Namespace) -> int:
    from study.design import OrderConstraints
    from study.design_files import write_study_design

    protocol = load_protocol(args.protocol, kind="human-study") if args.protocol else None
    if args.out is None:
        raise TartError("--out is required (the folder for the design files)")
    fabrics = _fabric_set(args, protocol)
    settings = protocol.design if protocol else None
    participants = (args.participants if args.participants is not None
                    else protocol.participants if protocol else 10)
    seed = args.seed if args.seed is not None else (protocol.seed if protocol else 0)
    repeats = (args.repeats if args.repeats is not None
               else settings.repeats_per_reference if settings else 4)
    rules = settings.constraints if settings else None
    constraints = OrderConstraints(
        no_repeat_reference=False if args.allow_repeat_reference else (
            rules.no_repeat_reference if rules else True),
        max_match_position_run=args.max_match_run or (
            rules.max_match_position_run if rules else None),
    )
    counterbalance = args.counterbalance or (settings.counterbalance if settings else "williams")
    minimise = not args.no_minimise_swaps and (settings.minimise_swaps if settings else True)
    paths = write_study_design(
        fabrics, participants, seed, args.out, repeats_per_reference=repeats,
        constraints=constraints, counterbalance=counterbalance, minimise_swaps=minimise,
        session=args.session, protocol=str(args.protocol) if args.protocol else None,
        force=args.force, title=protocol.name if protocol else "",
    )
    print(f"wrote {len(paths)} participant design(s) for fabrics {','.join(fabrics)} "
          f"(seed {seed}) under {args.out}")
    for path in paths:
        print(f"  {path}")
    return 0


def run_simulate_participants(args: argparse.Namespace) -> int:
    from protocols import find_records
    from study.fabric_selection import read_confusion
    from study.simulate import simulate_participants
    from study.simulate_settings import MODEL_OPTIONS, SimulateSettings

    names = [n for n in SimulateSettings.model_fields if n != "model"] + list(MODEL_OPTIONS)
    options = SimulateSettings.from_options({name: getattr(args, name) for name in names})
    similarity = read_confusion(options.similarity) if options.similarity else None
    if not options.force and options.out.exists():
        taken = [p for p in find_records(options.out)["trials"]
                 if p.name.startswith(f"sub-{options.prefix}")]
        if taken:
            raise TartError(f"{taken[0]}: already exists; choose another --out or pass --force")
    paths = simulate_participants(options.design, options.n, options.seed, options.out,
                                  options.model, similarity, prefix=options.prefix,
                                  session=options.session,
                                  provenance={"similarity": str(options.similarity)
                                              if options.similarity else None},
                                  similarity_source=f"--similarity {options.similarity}")
    print(f"wrote {len(paths)} simulated participant(s) (agent_kind = simulated, seed "
          f"{options.seed}) under {options.out}")
    return 0


def run_design_check(args: argparse.Namespace) -> int:
    from study.design import OrderConstraints
    from study.design_check import check_design
    from study.design_files import read_designs

    design = read_designs(args.paths)
    constraints = OrderConstraints(no_repeat_reference=not args.allow_repeat_reference,
                                   max_match_position_run=args.max_match_run)
    problems = check_design(design, constraints)
    participants = design["participant"].nunique()
    if problems:
        for problem in problems:
            print(problem)
        print(f"{len(problems)} violation(s) in {participants} participant design(s)")
        return 1
    print(f"ok: {participants} participant design(s), {len(design)} trials, no violations")
    return 0
