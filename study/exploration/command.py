"""``tart fit exploration DATA``: each participant's way of exploring, fitted from their touches.

``tart fit`` is the home of fits of a behavioural model to records (one subcommand per
model); ``exploration`` is the exploration model of ``study/simulate.py``. It writes the
fit file (``--out``, default ``DATA/derivatives/exploration/task-fabric4afc_exploration.tsv``,
the BIDS place of derived data, where ``tart analyze DATA`` finds it) and the model
comparison beside it (``..._explorationmodels.tsv``), each with a JSON sidecar.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protocols import TartError
from protocols.exploration import EXPLORATION_SUFFIX, models_path

__all__ = ["DEFAULT_OUT", "add_fit_parser", "run_fit_exploration"]

DEFAULT_OUT = Path("derivatives") / "exploration" / f"task-fabric4afc{EXPLORATION_SUFFIX}"
"""Where the fit goes, relative to the data folder, unless ``--out`` says otherwise."""


def add_fit_parser(subparsers: argparse._SubParsersAction) -> None:
    """``tart fit exploration``."""
    from study.exploration.sequences import TOUCH_RULES

    fit = subparsers.add_parser(
        "fit", help="fit a behavioural model to participants' records",
        description="Fit a behavioural model to each participant's records.")
    models = fit.add_subparsers(dest="fit_command", metavar="exploration")
    parser = models.add_parser(
        "exploration", help="each participant's way of exploring (the model of "
                            "tart simulate participants), with intervals",
        description="Maximum-likelihood fit of the exploration model (first-visit sweep, "
                    "revisits of the reference and of the comparison finally chosen, "
                    "positional preference, touch counts growing with difficulty) to every "
                    "participant under DATA, with 95 %% profile-likelihood intervals, and "
                    "the next-visit models compared by leave-one-trial-out log-likelihood "
                    "per touch. The robot strategy {name: human, fit: FILE} plays a fitted "
                    "participant; tart analyze DATA shows the fit.")
    parser.add_argument("data", metavar="DATA", type=Path, help="data folder (participants' "
                        "*_beh.tsv and *_events.tsv; robot runs there are skipped)")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE",
                        help=f"the fit file, a .tsv (default: DATA/{DEFAULT_OUT.as_posix()})")
    parser.add_argument("--similarity", type=Path, default=None, metavar="PATH",
                        help="fabric-similarity matrix (CSV/TSV, as tart simulate "
                             "participants --similarity): the layouts' difficulty, so the "
                             "touches' slope can be estimated")
    parser.add_argument("--touches", choices=TOUCH_RULES, default="prefer-video",
                        help="one touch source per trial: video-coded, live-coded, or video "
                             "when a trial has it (default: %(default)s)")
    parser.add_argument("--force", action="store_true", help="overwrite an earlier fit")
    parser.set_defaults(func=run_fit_exploration)
    fit.set_defaults(func=lambda args: (fit.print_help(), 2)[1])


def run_fit_exploration(args: argparse.Namespace) -> int:
    """Run ``tart fit exploration`` (every check before the fit, the files after it)."""
    from study.exploration.fit import fit_folder, write_fit

    data = Path(args.data)
    if not data.is_dir():
        raise TartError(f"{data}: no such folder")
    out = Path(args.out) if args.out is not None else data / DEFAULT_OUT
    if out.suffix != ".tsv":
        raise TartError(f"--out {out}: a fit file is a .tsv")
    if out.exists() and out.is_dir():
        raise TartError(f"--out {out}: is a folder; give the fit file's name")
    if not args.force:
        for path in (out, models_path(out)):
            if path.exists():
                raise TartError(f"{path}: already exists; choose another --out or pass --force")
    similarity = None
    if args.similarity is not None:
        from study.fabric_selection import read_confusion

        if not Path(args.similarity).is_file():
            raise TartError(f"--similarity {args.similarity}: no such file")
        similarity = read_confusion(args.similarity)
    parameters, models = fit_folder(data, similarity, args.touches,
                                    similarity_source=f"--similarity {args.similarity}")
    provenance = {"data": str(data), "touches": args.touches,
                  "similarity": str(args.similarity) if args.similarity else None}
    fit_path, models_file = write_fit(out, parameters, models, provenance)
    agents = parameters["agent"].nunique()
    print(f"fitted the exploration model to {agents} participant(s): {fit_path}")
    print(f"  next-visit models compared (held-out log-likelihood per touch): {models_file}")
    wide = parameters.pivot(index="agent", columns="parameter", values="estimate")
    best = models[models["best"] == 1].set_index("agent")["model"]
    for agent in wide.index:
        row = wide.loc[agent]
        print(f"  {agent}: revisit_reference {_fmt(row['revisit_reference'])}, revisit_chosen "
              f"{_fmt(row['revisit_chosen'])}, right_to_left {_fmt(row['right_to_left'])}; "
              f"best model: {best.get(agent, 'n/a')}")
    return 0


def _fmt(value: float) -> str:
    return "n/a" if value != value else f"{value:.2f}"
