"""``tart demo``: the end-to-end pipeline on the embedded synthetic fabrics.

Design a study of 10 participants on the 8 hardest synthetic fabrics, simulate
the participants (``tart simulate participants``: model-made, labelled
apart from humans everywhere), run the robot strategies matched to them
(``tart robot run --matched-to``: every participant trial repeated with that
trial's touch budget), then analyse it all — the whole human–robot
comparison, with simulated participants standing in for the humans. Each step
is a wing's own public function; this module only strings them together::

    OUT/design/                 the study design (tart design) and the fabrics' similarity
    OUT/robot-demo.yaml         the robot protocol of the matched runs
    OUT/data/sub-sim*/          simulated participants' records
    OUT/data/derivatives/tart-robot/sub-<run>/
                                robot records, one run per strategy and participant
    OUT/report/                 the analysis (tart analyze)

A rerun into the same folder rewrites the (seeded, identical) design and
participants and skips the robot trials already done.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

DEMO_FABRICS = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]
"""The 8 hardest fabrics of the default catalogue (``tart robot difficulty``)."""

DEMO_STRATEGIES = ["variance", "random", "yoto"]
"""The paper's best strategy, its random baseline and YOTO, matched to the participants'
touch budgets (Entropy too would add a third to the robot time; ``tart robot run`` runs it)."""

DEMO_TRIALS = 8
"""Trials per simulated participant: the first block of their order (every fabric the
reference once), which keeps the demo's 10 × 8 × 3 matched robot trials to a few minutes
(README: the time measured by ``benchmarks/readme_figures.py --only demo``)."""

SIMILARITY_NAME = "fabric-similarity.tsv"

_PROTOCOL = """\
# The robot side of `tart demo`: every strategy matched to the simulated participants
# (`tart robot run robot-demo.yaml --matched-to data/`), the fast default model:
# the packaged tactile-v1 trunk, frozen, with a trained MC-dropout head.
kind: robot-run
name: demo
description: tart demo, matched to the simulated participants
seed: {seed}
layouts:
  design: design/task-fabric4afc_canonical_design.tsv
strategies: [{strategies}]
model:
  weights: tactile-v1
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser(
        "demo", help="run the whole pipeline on synthetic fabrics",
        description="Design a study for 10 participants on 8 synthetic fabrics, simulate the "
                    "participants, run the robot strategies matched to them (each trial with "
                    "its participant's touch budget), and analyse the records: the whole "
                    "participants-versus-robot comparison. A rerun into the same folder skips "
                    "finished robot trials.")
    demo.add_argument("--out", default="demo-output", help="output folder (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=7)
    demo.add_argument("--participants", type=int, default=10,
                      help="simulated participants (default: %(default)s)")
    demo.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                      help="robot trials run side by side in this many processes (the records "
                           "are the same; default: %(default)s)")
    demo.add_argument("--trials", type=int, default=DEMO_TRIALS,
                      help="each participant's first N trials (default: %(default)s, one "
                           "block; 32 = the whole session)")
    demo.add_argument("--no-progress", action="store_true", help="no progress bars")
    demo.set_defaults(func=run_demo)


def _analyze(data: Path, report: Path) -> Path | None:
    """``analysis.analyze(DATA, REPORT)`` (what ``tart analyze`` runs), if the wing is installed.

    Returns the report's ``report.html``, or None without the analysis wing.
    """
    try:
        from analysis import analyze
    except ImportError:
        return None
    start = time.perf_counter()
    path = analyze(data, report)
    print(f"      report: {path} ({time.perf_counter() - start:.1f} s)")
    return path


def _since(start: float) -> str:
    """`` (12.3 s)``: the seconds a step took, for the step's line."""
    return f" ({time.perf_counter() - start:.1f} s)"


def _write_similarity(path: Path, fabrics: list[str], matrix) -> None:
    """The texture-feature 2AFC error of every fabric pair as a fabric × fabric TSV.

    A pair never confused in the measured touches gets 0.005 instead of 0, so
    every fabric has some similarity to the others (a row of zeros is no input).
    """
    from protocols import atomic_write_text

    lines = ["fabric\t" + "\t".join(fabrics)]
    for i, fabric in enumerate(fabrics):
        cells = ["0" if i == j else f"{max(float(matrix[i, j]), 0.005):.6f}"
                 for j in range(len(fabrics))]
        lines.append(fabric + "\t" + "\t".join(cells))
    atomic_write_text(path, "\n".join(lines) + "\n")


def run_demo(args: argparse.Namespace) -> int:
    from protocols import atomic_write_text
    from robot.execution.driver import run_protocol
    from robot.sensors.interface import make_sensor
    from robot.survey.difficulty import measure_difficulty
    from study.design_files import write_study_design
    from study.fabric_selection import read_confusion
    from study.simulate import SimulationModel, simulate_participants

    start = time.perf_counter()
    out = Path(args.out)
    n = max(1, args.participants)
    paths = write_study_design(fabrics=DEMO_FABRICS, participants=n, seed=args.seed,
                               out=out / "design", force=True, title="tart demo")
    print(f"[1/5] design: {len(paths)} participant order(s) under {out / 'design'}"
          f"{_since(start)}")

    stage = time.perf_counter()
    sensor = make_sensor("synthetic")
    try:
        difficulty = measure_difficulty(sensor, DEMO_FABRICS, touches=12, seed=args.seed)
    finally:
        sensor.close()
    similarity_path = out / "design" / SIMILARITY_NAME
    _write_similarity(similarity_path, DEMO_FABRICS, difficulty.pair_confusion)
    print(f"[2/5] fabric similarity (texture-feature 2AFC error of each pair): "
          f"{similarity_path}{_since(stage)}")

    stage = time.perf_counter()
    model = SimulationModel(video_share=0.1)
    simulate_participants(out / "design", n, args.seed, out / "data", model,
                          read_confusion(similarity_path), trials=max(1, args.trials),
                          provenance={"similarity": str(similarity_path)})
    print(f"[3/5] {n} simulated participant(s) (agent_kind = simulated, not people), "
          f"first {max(1, args.trials)} trials of their order: {out / 'data'}{_since(stage)}")

    protocol = out / "robot-demo.yaml"
    atomic_write_text(protocol, _PROTOCOL.format(seed=args.seed,
                                                 strategies=", ".join(DEMO_STRATEGIES)))
    print(f"[4/5] robot: {', '.join(DEMO_STRATEGIES)} matched to every participant trial "
          f"({protocol})")
    stage = time.perf_counter()
    summary = run_protocol(protocol, out / "data", matched_to=out / "data",
                           progress=not args.no_progress, workers=max(1, args.workers))
    print(f"      {summary.trials_run} trial(s) run, {summary.trials_skipped} already done; "
          f"{len(summary.runs)} runs under {out / 'data' / 'derivatives' / 'tart-robot'}"
          f"{_since(stage)}")
    print("[5/5] analysis")
    report = _analyze(out / "data", out / "report")
    elapsed = time.perf_counter() - start
    if report is None:
        print("      skipped: this installation has no `tart analyze` (analysis wing); the "
              f"records are under {out / 'data'}")
        print(f"demo done in {elapsed / 60:.1f} min: {out / 'data'}")
        return 0
    print(f"demo done in {elapsed / 60:.1f} min; report: {report}")
    return 0
