"""Subcommands of the ``robot`` wing (registered into ``tart`` by :mod:`tart.cli`).

``tart robot COMMAND``; each group of commands registers itself in its own
function below so that later additions (the trial loop, the hardware) merge
cleanly.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from robot.core.errors import SensorError

if TYPE_CHECKING:
    import pandas as pd
    from pydantic import BaseModel

M = TypeVar("M", bound="BaseModel")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this wing's subcommands to the ``tart`` parser."""
    robot = subparsers.add_parser("robot", help="the robot side: sensors, fabrics, runs")
    robot_sub = robot.add_subparsers(dest="robot_command", metavar="COMMAND")
    robot.set_defaults(func=lambda args: (robot.print_help(), 2)[1])
    register_sensor_commands(robot_sub)
    register_run_commands(robot_sub)
    register_hardware(robot_sub)
    register_sweep(robot_sub)
    register_pretrain(robot_sub)
    register_prior(robot_sub)
    register_classify(robot_sub)


# --------------------------------------------------------------------------- sensors


def _fabric_list(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [f.strip() for f in text.split(",") if f.strip()]


def _add_catalogue_args(parser: argparse.ArgumentParser, *, typed: bool = True) -> None:
    """The catalogue, fabrics, seed and cache options; ``typed=False`` leaves ``--seed`` as
    text, for a command whose options model converts and checks it."""
    parser.add_argument("--catalogue", metavar="YAML",
                        help="fabric catalogue: a YAML file or a packaged name, wovens "
                        "(default: the 25 woven fabrics), families (knits, piles, "
                        "felts, leno) or ablation-hard (the hard set of the paper's "
                        "ablation)")
    parser.add_argument("--fabrics", metavar="IDS", help="comma-separated subset, e.g. F01,F02")
    parser.add_argument("--seed", type=int if typed else str, default=0,
                        help="seed of the poses (default: 0)")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="touch cache (default: $TART_CACHE_DIR or ~/.cache/tart/touches)")
    parser.add_argument("--no-cache", action="store_true", help="render afresh, write no cache")


def register_sensor_commands(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot fabrics`` and ``tart robot difficulty``."""
    fabrics = robot_sub.add_parser(
        "fabrics", help="write a contact sheet (PNG) of the synthetic fabric catalogue")
    fabrics.add_argument("--out", required=True, metavar="DIR", help="output folder")
    fabrics.add_argument("--touches", type=int, default=4, help="touches per fabric (default: 4)")
    fabrics.add_argument("--scale", type=float, default=0.5,
                         help="thumbnail size relative to 320x240 (default: 0.5)")
    fabrics.add_argument("--columns", type=int, default=5, help="fabrics per row (default: 5)")
    fabrics.add_argument("--colors", type=int, default=None,
                         help="quantise the PNG to this many colours (smaller file)")
    _add_catalogue_args(fabrics)
    fabrics.set_defaults(func=run_fabrics)

    difficulty = robot_sub.add_parser(
        "difficulty", help="measure how hard the catalogue is with texture features")
    difficulty.add_argument("--touches", type=int, default=12,
                            help="touches per fabric (default: 12)")
    difficulty.add_argument("--trials", type=int, default=2000,
                            help="simulated 4AFC trials (default: 2000)")
    difficulty.add_argument("--out", metavar="DIR", help="also write difficulty.json here")
    _add_catalogue_args(difficulty)
    difficulty.set_defaults(func=run_difficulty)

    dataset = robot_sub.add_parser(
        "dataset", help="check a recorded tactile data set for replay (reads every image)")
    dataset.add_argument("root", help="the data set's folder")
    dataset.add_argument("--pattern", default="{fabric}/{sample}.{ext}",
                         help="relative path pattern (default: %(default)s)")
    dataset.add_argument("--resize", action="store_true",
                         help="accept images of another size (resized to 320x240 on replay)")
    dataset.add_argument("--min-samples", type=int, default=1,
                         help="fewest samples a fabric may have (default: 1)")
    dataset.set_defaults(func=run_dataset)


def _sensor_and_fabrics(args: argparse.Namespace):
    return _synthetic_sensor(args.catalogue, _fabric_list(args.fabrics),
                             cache_dir=args.cache_dir, use_cache=not args.no_cache)


def _synthetic_sensor(catalogue: str | None, fabrics: Any, *, cache_dir: Any,
                      use_cache: bool):
    """The synthetic sensor of a catalogue and the chosen fabrics (all by default)."""
    from robot.sensors.synthetic import SyntheticSensor

    sensor = SyntheticSensor(catalogue, cache_dir=cache_dir, use_cache=use_cache)
    chosen = list(fabrics or ()) or list(sensor.fabrics)
    unknown = [f for f in chosen if f not in sensor.catalogue]
    if unknown:
        raise SensorError(f"--fabrics: not in the catalogue: {', '.join(unknown)} "
                          f"(known: {', '.join(sensor.fabrics)})")
    return sensor, chosen


def run_fabrics(args: argparse.Namespace) -> int:
    from robot.survey.contact_sheet import contact_sheet, write_contact_sheet

    if args.colors is not None and not 2 <= args.colors <= 256:
        raise SensorError("--colors must be in 2..256")
    sensor, chosen = _sensor_and_fabrics(args)
    names = {f: sensor.catalogue[f].name for f in chosen}
    sheet = contact_sheet(sensor, chosen, names=names, touches=args.touches, seed=args.seed,
                          scale=args.scale, columns=args.columns)
    target = Path(args.out) / "fabrics-contact-sheet.png"
    try:
        path = write_contact_sheet(target, sheet, colors=args.colors)
    except OSError as exc:
        raise SensorError(f"{target}: cannot write ({exc.strerror or exc})") from None
    print(f"contact sheet: {len(chosen)} fabrics x {args.touches} touches -> {path} "
          f"({sensor.misses} rendered, {sensor.hits} from the cache)")
    return 0


def run_difficulty(args: argparse.Namespace) -> int:
    import json

    from protocols.atomic import atomic_write_text
    from robot.survey.difficulty import measure_difficulty

    if args.touches < 3 or args.trials < 1:
        raise SensorError("--touches must be >= 3 and --trials >= 1")
    sensor, chosen = _sensor_and_fabrics(args)
    result = measure_difficulty(sensor, chosen, touches=args.touches, seed=args.seed,
                                trials=args.trials)
    print(result.summary())
    if args.out:
        target = Path(args.out) / "difficulty.json"
        try:
            path = atomic_write_text(target, json.dumps(result.as_dict(), indent=2) + "\n")
        except OSError as exc:
            raise SensorError(f"{target}: cannot write ({exc.strerror or exc})") from None
        print(f"written: {path}")
    return 0


def run_dataset(args: argparse.Namespace) -> int:
    from robot.sensors.replay import ReplaySensor

    sensor = ReplaySensor(args.root, pattern=args.pattern, resize=args.resize,
                          min_samples=args.min_samples)
    sensor.verify()
    counts = {fabric: len(sensor.samples(fabric)) for fabric in sensor.fabrics}
    print(f"{args.root}: {len(counts)} fabrics, {sum(counts.values())} images, "
          f"{min(counts.values())}-{max(counts.values())} per fabric; all readable")
    return 0


# --------------------------------------------------------------------------- runs


def register_run_commands(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot run PROTOCOL.yaml [--matched-to DATA_DIR]``."""
    run = robot_sub.add_parser(
        "run", help="run robot trials from a robot-run protocol (resumable)",
        description="Run the strategies of a robot-run protocol and write trials, touches "
                    "and rounds records under OUT/derivatives/tart-robot/sub-<run>/beh/. A rerun "
                    "skips finished trials.")
    run.add_argument("protocol", metavar="PROTOCOL.yaml",
                     help="a robot-run protocol file, or the name of a shipped one "
                          "(e.g. robot-default)")
    run.add_argument("--out", default="robot-output", metavar="DIR",
                     help="data folder for the records (default: %(default)s)")
    run.add_argument("--matched-to", metavar="DATA_DIR",
                     help="repeat every participant trial under DATA_DIR with its touch budget")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     dest="overrides",
                     help="override a protocol field, validated like the file and recorded in "
                          "the provenance (e.g. --set model.dropout=0.15; repeatable)")
    run.add_argument("--workers", type=int, default=1, metavar="N",
                     help="run N trials side by side in local processes (records are the same; "
                          "default: %(default)s)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(func=run_robot)


def run_robot(args: argparse.Namespace) -> int:
    from protocols.paths import robot_derivative
    from robot.execution.driver import run_protocol

    summary = run_protocol(args.protocol, args.out, matched_to=args.matched_to,
                           overrides=args.overrides, progress=not args.no_progress,
                           workers=args.workers)
    print(f"robot: {summary.trials_run} trial(s) run, {summary.trials_skipped} already done, "
          f"{len(summary.runs)} run(s) under {robot_derivative(args.out)}")
    if summary.raised_budgets:
        print(f"robot: {summary.raised_budgets} participant trial(s) had fewer than 5 touches; "
              "their robot budget was raised to 5 (recorded as raised_budgets in each run's "
              "sidecar)")
    return 0


# --------------------------------------------------------------------------- hardware


def register_hardware(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot sensor``, ``tart robot calibrate`` and ``tart robot run --dry-run``."""
    from robot.cli import hardware as hardware_cli

    sensor = robot_sub.add_parser(
        "sensor", help="the live GelSight Mini: snapshot, preview or a frame check",
        description="Open the GelSight Mini (found by name, or --device) and write a snapshot, "
                    "show a live preview, or print its frame size and rate.")
    sensor.add_argument("--device", metavar="INDEX|PATH",
                        help="camera index, /dev/video* or /dev/v4l/by-id/... path, or a video "
                             "file (default: the first device named GelSight)")
    sensor.add_argument("--snapshot", metavar="FILE.png", help="write one processed image")
    sensor.add_argument("--preview", action="store_true", help="live preview window")
    sensor.add_argument("--frames", type=int, default=10,
                        help="frames to read for the check / preview (0: preview until closed)")
    from robot.sensors.gelsight import DEFAULT_CROP, DEFAULT_TIMEOUT_S  # declared once there

    sensor.add_argument("--crop", type=float, default=DEFAULT_CROP,
                        help="border fraction cropped (default: %(default)s)")
    sensor.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S,
                        help="seconds to wait for a frame (default: %(default)s)")
    sensor.set_defaults(func=hardware_cli.run_sensor)

    calibrate = robot_sub.add_parser(
        "calibrate", help="guide the Franka to each platform and write the calibration",
        description="Connect to the Franka, ask for the arm to be guided by hand onto each of "
                    "the five platforms in turn (Enter records the pose) and write the "
                    "calibration file that `arm: {kind: franka, calibration: FILE}` names.")
    calibrate.add_argument("--host", required=True, help="the robot's (FCI) address")
    calibrate.add_argument("--out", required=True, metavar="FILE.yaml", help="calibration file")
    from robot.arm.calibration import DEFAULT_HOVER_HEIGHT_M, DEFAULT_MARGIN_M  # declared there

    calibrate.add_argument("--hover", type=float, default=DEFAULT_HOVER_HEIGHT_M,
                           help="hover height above each platform, m (default: %(default)s)")
    calibrate.add_argument("--margin", type=float, default=DEFAULT_MARGIN_M,
                           help="workspace margin around the platforms, m (default: %(default)s)")
    calibrate.add_argument("--force", action="store_true", help="replace an existing file")
    calibrate.set_defaults(func=hardware_cli.run_calibrate)

    run = robot_sub.choices.get("run")
    if run is not None:
        run.add_argument("--dry-run", action="store_true",
                         help="print the planned arm motions and check the limits; move nothing")
        real = run.get_default("func")

        def run_or_plan(args: argparse.Namespace) -> int:
            if args.dry_run:
                return hardware_cli.dry_run(args.protocol, args.matched_to,
                                            overrides=args.overrides)
            return real(args)

        run.set_defaults(func=run_or_plan)


# --------------------------------------------------------------------------- options


def _validated(model: type[M], values: dict[str, Any], options: dict[str, str]) -> M:
    """``model(**values)``, or one ``TartError`` line naming each refused option.

    ``options`` maps a field of ``model`` (dotted for a nested settings model) to the
    option that sets it. Values left ``None`` take the model's default.
    """
    from pydantic import ValidationError

    from protocols import TartError

    def drop_none(data: dict[str, Any]) -> dict[str, Any]:
        return {k: drop_none(v) if isinstance(v, dict) else v for k, v in data.items()
                if v is not None}

    try:
        return model(**drop_none(values))
    except ValidationError as exc:
        raise TartError("; ".join(_fault(e, options) for e in exc.errors())) from None


def _fault(error: Any, options: dict[str, str]) -> str:
    """One refused value, as ``--option: what is wrong`` (scikit-learn's one shape)."""
    loc = ".".join(str(p) for p in error["loc"] if not isinstance(p, int))
    option = options.get(loc, loc.replace("_", "-") or "options")
    kind, ctx, got = error["type"], error.get("ctx", {}), error.get("input")
    bounds = {"greater_than_equal": ("at least", "ge"), "greater_than": ("more than", "gt"),
              "less_than_equal": ("at most", "le"), "less_than": ("less than", "lt")}
    if kind in bounds:
        words, key = bounds[kind]
        return f"{option} must be {words} {ctx[key]} (got {got})"
    if kind == "value_error":
        return f"{option}: {ctx.get('error', error['msg'])}"
    if kind == "literal_error":
        return f"{option}: expected {ctx.get('expected')}, got {got!r}"
    if kind.startswith("int_"):
        return f"{option}: expected a whole number, got {got!r}"
    if kind.startswith("float_"):
        return f"{option}: expected a number, got {got!r}"
    return f"{option}: {error['msg']} (got {got!r})"


# --------------------------------------------------------------------------- sweeps


_SWEEP_OPTIONS = {"sweep": "SWEEP.yaml", "out": "--out", "address": "--address",
                  "workers": "--workers", "overrides": "--set", "progress": "--no-progress"}


def register_sweep(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot sweep SWEEP.yaml --out DIR [--address auto|HOST:PORT] [--workers N]``.

    The options are :class:`robot.execution.sweep.SweepOptions`, checked before the sweep
    file is read (values are left as text here: the model converts and checks them).
    """
    sweep = robot_sub.add_parser(
        "sweep", help="run every cell of a robot-sweep file (Ray; resumable)",
        description="Validate every cell of a robot-sweep file, then run every trial of every "
                    "cell (as Ray tasks, or in this process with --workers 1) and write each "
                    "cell's records under OUT/<cell label>/derivatives/tart-robot/. A rerun skips "
                    "finished trials.")
    sweep.add_argument("sweep", metavar="SWEEP.yaml",
                       help="a robot-sweep file, or the name of a shipped one "
                            "(e.g. robot-sweep-ablation)")
    sweep.add_argument("--out", required=True, metavar="DIR", help="data folder for the records")
    sweep.add_argument("--address", metavar="auto|HOST:PORT",
                       help="join a running Ray cluster (default: start a local Ray)")
    sweep.add_argument("--workers", metavar="N",
                       help="trials at once: 1 runs in this process without Ray; N > 1 on a "
                            "local Ray with N CPUs (default: all CPUs), or at most N at once "
                            "on the --address cluster")
    sweep.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       dest="overrides",
                       help="set a protocol field in every cell, after the sweep's own "
                            "(e.g. --set layouts.random.trials=2; repeatable)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(func=run_sweep_command)


def run_sweep_command(args: argparse.Namespace) -> int:
    import time

    from robot.execution.sweep import SweepOptions, run_sweep

    options = _validated(SweepOptions, {
        "sweep": args.sweep, "out": args.out, "address": args.address, "workers": args.workers,
        "overrides": args.overrides, "progress": not args.no_progress}, _SWEEP_OPTIONS)
    started = time.perf_counter()
    result = run_sweep(options.sweep, options.out, workers=options.workers,
                       address=options.address, overrides=list(options.overrides),
                       progress=options.progress)
    wall = time.perf_counter() - started
    run = sum(s.trials_run for s in result.summaries)
    done = sum(s.trials_skipped for s in result.summaries)
    where = "in this process" if options.workers == 1 and not options.address else "on Ray"
    nodes = {p.node for _, p in result.placements}
    if nodes:
        where += f" ({len(nodes)} node(s))"
    print(f"sweep {result.sweep.spec.name}: {len(result.sweep.cells)} cell(s), {run} trial(s) "
          f"run {where}, {done} already done, {wall:.1f} s; records under {Path(args.out)}")
    print("per-trial compute (sum of the rounds' compute_s) per cell:")
    print(result.table())
    return 0


# --------------------------------------------------------------------------- pretraining

_PRETRAIN_OPTIONS = {
    "out": "--out", "force": "--force", "replay": "--replay",
    "fabrics_per_structure": "--fabrics-per-structure", "exclude_family": "--exclude-family",
    "touches": "--touches", "threads": "--threads", "cache_dir": "--cache-dir",
    "progress": "--no-progress", "settings.objective": "--objective",
    "settings.background": "--no-background", "settings.steps": "--steps",
    "settings.batch_fabrics": "--batch-fabrics", "settings.seed": "--seed",
    "settings.augment": "--augment"}


def register_pretrain(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot pretrain --out FILE [--objective simclr|supervised] ...``.

    The options are :class:`robot.training.settings.PretrainOptions` (defaults and checks
    there; values are left as text here: the model converts and checks them).
    """
    from robot.training.settings import PretrainOptions, PretrainSettings

    d, o = PretrainSettings(), PretrainOptions.model_fields
    pre = robot_sub.add_parser(
        "pretrain", help="pretrain a tactile trunk on synthetic touches (and a lab's recordings)",
        description="Render touches of many random fabrics of every family (minus any "
                    "--exclude-family), optionally add a lab's recordings (--replay), train "
                    "Inception-S's trunk on them and write the weights with a model card "
                    "(FILE and FILE.json). Same seed and thread count, same weights.")
    pre.add_argument("--out", required=True, metavar="FILE", help="weights file to write (.pt)")
    pre.add_argument("--objective", default=d.objective, metavar="simclr|supervised",
                     help="contrastive (two touches of one fabric are positives) or fabric "
                          "identity (default: %(default)s)")
    pre.add_argument("--no-background", dest="background", action="store_false",
                     help="train on raw touches (default: subtract the no-contact frame)")
    pre.add_argument("--augment", nargs="?", const="pressure,lighting,wear", default="",
                     metavar="KINDS",
                     help="also vary each view as a GelSight's touches vary: a comma list of "
                          "pressure, lighting, wear (alone: all three; default: rotation only)")
    pre.add_argument("--exclude-family", action="append", default=[], metavar="FAMILY",
                     help="leave a family out (repeatable; an unknown name is refused "
                          "with the list of known families)")
    pre.add_argument("--fabrics-per-structure", default=o["fabrics_per_structure"].default,
                     metavar="N",
                     help="random fabrics drawn per structure; 0 with --replay trains on the "
                          "recordings alone (default: %(default)s)")
    pre.add_argument("--touches", default=o["touches"].default, metavar="N",
                     help="touches per fabric (default: %(default)s)")
    pre.add_argument("--replay", metavar="DIR",
                     help="also train on a lab's recordings (a replay data set folder)")
    pre.add_argument("--steps", default=d.steps, help="optimiser steps (default: %(default)s)")
    pre.add_argument("--batch-fabrics", default=d.batch_fabrics, metavar="N",
                     help="fabrics per batch, two touches each (default: %(default)s)")
    pre.add_argument("--seed", default=d.seed, help="seed (default: %(default)s)")
    pre.add_argument("--threads", default=o["threads"].default,
                     help="torch threads (default: %(default)s)")
    pre.add_argument("--cache-dir", metavar="DIR",
                     help="touch cache (default: $TART_CACHE_DIR or ~/.cache/tart/touches)")
    pre.add_argument("--force", action="store_true", help="overwrite an existing FILE")
    pre.add_argument("--no-progress", action="store_true", help="no progress bar")
    pre.set_defaults(func=run_pretrain)


def run_pretrain(args: argparse.Namespace) -> int:
    from robot.training.settings import PretrainOptions

    options = _validated(PretrainOptions, {
        "out": args.out, "force": args.force, "replay": args.replay,
        "fabrics_per_structure": args.fabrics_per_structure,
        "exclude_family": args.exclude_family, "touches": args.touches, "threads": args.threads,
        "cache_dir": args.cache_dir, "progress": not args.no_progress,
        "settings": {"objective": args.objective, "background": args.background,
                     "steps": args.steps, "batch_fabrics": args.batch_fabrics,
                     "seed": args.seed, "augment": args.augment}}, _PRETRAIN_OPTIONS)
    return pretrain_command(options, command=["tart", *getattr(args, "argv", [])])


def pretrain_command(options: Any, *, command: list[str]) -> int:
    """``tart robot pretrain`` on validated :class:`~robot.training.settings.PretrainOptions`:
    the recordings are read first, then the synthetic fabrics rendered, then the trunk
    trained and written."""
    import shlex

    import numpy as np
    import torch
    from tqdm import tqdm

    from protocols import TartError
    from robot.fabrics.catalogue import FAMILIES
    from robot.fabrics.sampler import random_catalogue
    from robot.training.pretrain import pretrain, save_trunk
    from robot.training.touchset import TouchSet, replay_touchset, synthetic_touchset

    settings, out = options.settings, options.out
    torch.set_num_threads(options.threads)
    recorded = None
    if options.replay is not None:  # the cheap input first: a bad data set stops here
        try:
            recorded = replay_touchset(options.replay)
        except TartError as exc:
            raise TartError(f"--replay: {exc}") from None
    parts = []
    if options.fabrics_per_structure:
        structures = [s for family, members in FAMILIES.items()
                      if family not in options.exclude_family for s in members]
        catalogue = random_catalogue(structures, options.fabrics_per_structure, settings.seed)
        print(f"pretrain: rendering {len(catalogue)} fabrics x {options.touches} touches "
              f"({', '.join(structures)})", flush=True)
        parts.append(synthetic_touchset(catalogue, options.touches, settings.seed,
                                        cache_dir=options.cache_dir))
    if recorded is not None:
        parts.append(recorded)
    touches = parts[0] if len(parts) == 1 else TouchSet(
        np.concatenate([p.images for p in parts]), parts[0].fabrics + parts[1].fabrics,
        parts[0].families + parts[1].families, parts[0].background)
    bar = tqdm(total=settings.steps, desc="pretrain", disable=not options.progress, unit="step")

    def progress(step: int, loss: float) -> None:
        bar.update(1)
        bar.set_postfix(loss=f"{loss:.3f}")

    model = pretrain(touches, settings, progress=progress)
    bar.close()
    model.card.update(excluded_families=sorted(options.exclude_family), threads=options.threads,
                      fabrics_per_structure=options.fabrics_per_structure,
                      touches_per_fabric=options.touches,
                      replay=str(options.replay) if options.replay is not None else None)
    card = save_trunk(model, out, command=shlex.join(command))
    print(f"pretrain: {settings.objective}, {len(touches)} touches of {card['fabrics']} fabrics, "
          f"{settings.steps} steps, final loss {card['final_loss']:.3f} -> {out} "
          f"({card['bytes'] / 1e6:.1f} MB, sha256 {card['sha256'][:12]})")
    return 0


# --------------------------------------------------------------------------- fabric prior

_PRIOR_OPTIONS = {
    "trunk": "--trunk", "out": "--out", "force": "--force", "exclude_family": "--exclude-family",
    "fabrics_per_structure": "--fabrics-per-structure", "touches": "--touches",
    "seed": "--seed", "rotations": "--rotations", "input_size": "--input-size",
    "threads": "--threads", "cache_dir": "--cache-dir"}


def register_prior(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot prior [--trunk NAME|FILE] [--exclude-family F] [--out FILE] ...``.

    The options are :class:`robot.training.settings.PriorOptions` (defaults and checks there).
    """
    from robot.training.settings import PriorOptions

    o = PriorOptions.model_fields
    pri = robot_sub.add_parser(
        "prior", help="learn a trunk's fabric prior (for model: plda) from synthetic touches",
        description="Render touches of random fabrics of every family (minus any "
                    "--exclude-family), embed them with the trunk as the plda learner does, "
                    "choose the prior's hyper-parameters by leaving one family out at a "
                    "time, and write the prior (default: TRUNK.prior.npz beside the trunk, "
                    "where model: {name: plda} looks for it).")
    pri.add_argument("--trunk", default=o["trunk"].default, metavar="NAME|FILE",
                     help="a packaged trunk or a tart robot pretrain file (default: "
                          "%(default)s)")
    pri.add_argument("--out", metavar="FILE", help="the prior file (default: beside the trunk)")
    pri.add_argument("--exclude-family", action="append", default=[], metavar="FAMILY",
                     help="leave a family out (repeatable)")
    pri.add_argument("--fabrics-per-structure", default=o["fabrics_per_structure"].default,
                     metavar="N", help="random fabrics per structure (default: %(default)s)")
    pri.add_argument("--touches", default=o["touches"].default, metavar="N",
                     help="touches per fabric (default: %(default)s)")
    pri.add_argument("--seed", default=o["seed"].default,
                     help="the fabrics' seed (default: %(default)s; the pretraining's is 0)")
    pri.add_argument("--rotations", default=o["rotations"].default, metavar="N",
                     help="rotated copies per touch, as model.rotations (default: %(default)s)")
    pri.add_argument("--input-size", metavar="ROWSxCOLS",
                     help="as model.input_size (default: 72x96)")
    pri.add_argument("--threads", default=o["threads"].default,
                     help="torch threads (default: %(default)s)")
    pri.add_argument("--cache-dir", metavar="DIR",
                     help="touch cache (default: $TART_CACHE_DIR or ~/.cache/tart/touches)")
    pri.add_argument("--force", action="store_true", help="overwrite an existing FILE")
    pri.set_defaults(func=run_prior)


def run_prior(args: argparse.Namespace) -> int:
    import shlex
    import time

    import torch

    from robot.fabrics.catalogue import FAMILIES
    from robot.training.fabric_prior import make_prior, prior_touchset
    from robot.training.settings import PriorOptions

    options = _validated(PriorOptions, {
        "trunk": args.trunk, "out": args.out, "force": args.force,
        "exclude_family": args.exclude_family,
        "fabrics_per_structure": args.fabrics_per_structure, "touches": args.touches,
        "seed": args.seed, "rotations": args.rotations, "input_size": args.input_size,
        "threads": args.threads, "cache_dir": args.cache_dir}, _PRIOR_OPTIONS)
    torch.set_num_threads(options.threads)
    structures = [s for family, members in FAMILIES.items()
                  if family not in options.exclude_family for s in members]
    started = time.perf_counter()
    print(f"prior: rendering {options.fabrics_per_structure} fabrics x {options.touches} "
          f"touches of each of {len(structures)} structures", flush=True)
    pool = prior_touchset(structures, options.fabrics_per_structure, options.touches,
                          options.seed, cache_dir=options.cache_dir)
    prior, _ = make_prior(options.trunk, pool, exclude=options.exclude_family,
                          rotations=options.rotations, input_size=options.input_size,
                          out=options.out, seed_of_fabrics=options.seed,
                          command=shlex.join(["tart", *getattr(args, "argv", [])]))
    selection = prior.card["selection"]
    print(f"prior: {len(pool)} touches of {prior.card['fabrics']} fabrics; chosen by leaving "
          f"each of {len(prior.card['families'])} families out: {prior.dims} coordinates, "
          f"shrinkage {prior.card['shrinkage']}, nu {prior.nu} (log score "
          f"{selection['log_score']:.3f}, accuracy {selection['accuracy']:.3f}) -> "
          f"{options.out} [{time.perf_counter() - started:.0f} s]")
    return 0


# --------------------------------------------------------------------------- supervised experiment

_CLASSIFY_OPTIONS = {
    "out": "--out", "models": "--models", "imagenet_weights": "--imagenet-weights",
    "trunk": "--trunk", "replay": "--replay", "catalogue": "--catalogue",
    "fabrics": "--fabrics", "threads": "--threads", "cache_dir": "--cache-dir",
    "use_cache": "--no-cache", "progress": "--no-progress", "input_size": "--input-size",
    "settings.runs": "--runs", "settings.train_per_fabric": "--train",
    "settings.val_per_fabric": "--val", "settings.steps": "--steps",
    "settings.eval_every": "--eval-every", "settings.input_size": "--input-size",
    "settings.seed": "--seed", "settings.device": "--device",
    "settings.patience": "--until-plateau"}


def register_classify(robot_sub: argparse._SubParsersAction) -> None:
    """``tart robot classify --out DATA_DIR [--models ...] [--runs N] ...``.

    The options are :class:`robot.training.settings.ClassifyOptions`; the models and
    what each needs come from the registry (:mod:`robot.model.registry`).
    """
    from robot.model.registry import DEFAULT_INPUT_SIZE, WEIGHTS_KINDS, model_names, model_spec
    from robot.training.settings import ClassifyOptions, ClassifySettings

    d, o = ClassifySettings(), ClassifyOptions.model_fields
    flag = {"imagenet": "--imagenet-weights", "trunk": "--trunk"}
    specs = [model_spec(m) for m in model_names("classify")]
    listed = ", ".join(s.name + (f" (needs {flag[s.weights]})" if s.weights_required and s.weights
                                 else "") for s in specs)
    bigger = sorted({(s.family, s.default_input) for s in specs if s.default_input})
    cls = robot_sub.add_parser(
        "classify", help="the paper's supervised experiment (Fig. 2): models trained on N "
                         "fabrics from 10 touches each",
        description="Train each model (every layer, no dropout) on train touches per fabric "
                    "and record training and validation accuracy every --eval-every steps, "
                    "for --runs runs, into "
                    "DATA_DIR/derivatives/tart-robot/classify/fig2_classify.tsv; "
                    "tart analyze DATA_DIR draws the paper's two panels.")
    cls.add_argument("--out", required=True, metavar="DATA_DIR", help="data folder")
    cls.add_argument("--models", default=",".join(o["models"].default),
                     help=f"comma-separated: {listed} (default: %(default)s)")
    cls.add_argument("--imagenet-weights", metavar="FILE",
                     help=f"{WEIGHTS_KINDS['imagenet']}, for the models that need one")
    cls.add_argument("--trunk", metavar="FILE", default=o["trunk"].default,
                     help=f"{WEIGHTS_KINDS['trunk']}, for the models that need one "
                          "(default: %(default)s)")
    cls.add_argument("--replay", metavar="DIR", help="a recorded data set instead of the "
                     "synthetic fabrics")
    cls.add_argument("--runs", default=d.runs, help="runs per model (default: %(default)s)")
    cls.add_argument("--train", default=d.train_per_fabric, metavar="N",
                     help="training touches per fabric (default: %(default)s)")
    cls.add_argument("--val", default=d.val_per_fabric, metavar="N",
                     help="validation touches per fabric (default: %(default)s)")
    cls.add_argument("--steps", default=d.steps, help="training steps (default: %(default)s); "
                     "with --until-plateau, the most a run may train")
    cls.add_argument("--until-plateau", metavar="N", default=None,
                     help="train each run until its validation accuracy has not risen above "
                          "its best for N evaluations in a row (the paper trains to "
                          "convergence); a run cut short is resumed from its last evaluation")
    cls.add_argument("--eval-every", default=d.eval_every, metavar="N",
                     help="steps between two evaluations (default: %(default)s)")
    cls.add_argument("--input-size", metavar="RxC",
                     help="model input, rows x columns (default: "
                          f"{'x'.join(map(str, DEFAULT_INPUT_SIZE))}, or "
                          + ", ".join(f"{'x'.join(map(str, size))} when an {family} model is "
                                      "asked for" for family, size in bigger)
                          + "; the paper: 240x320, on a GPU)")
    cls.add_argument("--device", default=d.device, metavar="cpu|cuda",
                     help="(default: %(default)s)")
    cls.add_argument("--threads", default=o["threads"].default,
                     help="torch threads (default: %(default)s)")
    cls.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_catalogue_args(cls, typed=False)
    cls.set_defaults(func=run_classify)


def _classify_key(args: argparse.Namespace, settings, fabrics: list[str]) -> dict:
    """What makes two classify calls' runs comparable (the runs and models may differ)."""
    key = {k: v for k, v in settings.model_dump().items() if k != "runs"}
    if key.get("patience") is None:  # records made before the plateau rule keep their key
        key.pop("patience", None)
    key["input_size"] = list(key["input_size"])
    return {"settings": key, "fabrics": list(fabrics),
            "touches": str(Path(args.replay).resolve()) if args.replay
            else f"synthetic:{args.catalogue or 'wovens'}",
            "trunk": args.trunk, "imagenet_weights": args.imagenet_weights}


def _earlier_classify_runs(target: Path, key: dict) -> pd.DataFrame:
    """The runs already in ``target`` if they were made with ``key``; writes the key if new."""
    import json

    import pandas as pd

    from protocols import TartError
    from protocols.atomic import atomic_write_text
    from protocols.records import CLASSIFY_COLUMNS as COLUMNS

    meta = target.with_suffix(".json")
    if not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(meta, json.dumps(key, indent=1) + "\n")
        return pd.DataFrame(columns=list(COLUMNS))
    try:
        earlier = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        earlier = None
    if earlier != key:
        what = "it has no readable settings file" if not isinstance(earlier, dict) else \
            "; ".join(_differences(earlier, key))
        raise TartError(f"{target}: made with other settings ({what}); choose another --out "
                        "to keep both")
    return pd.read_csv(target, sep="\t")


def _differences(earlier: dict, now: dict) -> list[str]:
    flat = {**earlier.get("settings", {}), **{k: v for k, v in earlier.items() if k != "settings"}}
    here = {**now["settings"], **{k: v for k, v in now.items() if k != "settings"}}
    return [f"{k} {flat.get(k)!r} there, {here.get(k)!r} here" for k in here
            if flat.get(k) != here.get(k)]


def _final_accuracy(record: pd.DataFrame) -> pd.DataFrame:
    """Per model, each run at its last step (a run trained to its plateau stops at its
    own): runs and train / validation accuracy (mean, SD over runs).

    The command's own summary line; ``tart analyze`` reports the record in full.
    """
    import pandas as pd

    last = record[record["step"] == record.groupby(["model", "run"])["step"].transform("max")]
    wide = last.pivot_table(index=["model", "run"], columns="split", values="accuracy")
    by_model = wide.groupby(level="model", sort=False)
    return pd.DataFrame({"runs": by_model.size(), "train_mean": by_model["train"].mean(),
                         "train_sd": by_model["train"].std(), "val_mean": by_model["val"].mean(),
                         "val_sd": by_model["val"].std()}).reset_index()


def run_classify(args: argparse.Namespace) -> int:
    from robot.training.settings import ClassifyOptions

    options = _validated(ClassifyOptions, {
        "out": args.out, "models": args.models, "imagenet_weights": args.imagenet_weights,
        "trunk": args.trunk, "replay": args.replay, "catalogue": args.catalogue,
        "fabrics": args.fabrics, "threads": args.threads, "cache_dir": args.cache_dir,
        "use_cache": not args.no_cache, "progress": not args.no_progress,
        "input_size": args.input_size,
        "settings": {"runs": args.runs, "train_per_fabric": args.train,
                     "val_per_fabric": args.val, "steps": args.steps,
                     "eval_every": args.eval_every, "seed": args.seed,
                     "device": args.device, "patience": args.until_plateau}},
        _CLASSIFY_OPTIONS)
    return classify_command(options, args)


def _load_weights_once(models: list[str], files: dict[str, str | None]) -> None:
    """Build every model that needs a weights file with it, once, before anything is written:
    a file that exists but does not load (another format, other shapes) is refused here, not
    after the runs of the models before it."""
    import torch

    from protocols import TartError
    from robot.model.registry import ModelError, model_spec

    options = {"imagenet": "--imagenet-weights", "trunk": "--trunk"}
    for name in models:
        spec = model_spec(name, "classify")
        if spec.weights and spec.weights_required:
            try:
                with torch.random.fork_rng(devices=[]):  # the runs' seeds stay their own
                    spec.build(num_classes=2, dropout=0.0, weights=files[spec.weights])
            except ModelError as exc:
                raise TartError(f"{options[spec.weights]}: {exc}") from None


def classify_command(options: Any, args: argparse.Namespace) -> int:
    """``tart robot classify`` on validated :class:`~robot.training.settings.ClassifyOptions`:
    the device and the touches are opened (a data set too small for the touches asked is
    refused here), then the record's folder is written, run by run."""
    import pandas as pd
    import torch
    from tqdm import tqdm

    from protocols import TartError
    from protocols.atomic import atomic_write_text
    from protocols.dataset import ensure_robot_derivative
    from protocols.paths import LEGACY_ROBOT_DIR
    from robot.training.classify_experiment import run_classification

    settings, models = options.settings, list(options.models)
    if settings.device == "cuda" and not torch.cuda.is_available():
        raise TartError("--device cuda: PyTorch sees no CUDA device (use --device cpu)")
    if options.replay is not None:
        from robot.sensors.replay import ReplaySensor

        try:
            sensor = ReplaySensor(options.replay, min_samples=settings.train_per_fabric
                                  + settings.val_per_fabric)
        except TartError as exc:
            raise TartError(f"--replay: {exc}") from None
        fabrics = list(options.fabrics or sensor.fabrics)
        unknown = [f for f in fabrics if f not in sensor.fabrics]
        if unknown:
            raise TartError(f"--fabrics: not in the data set {options.replay}: "
                            f"{', '.join(unknown)} (known: {', '.join(sensor.fabrics)})")
    else:
        sensor, fabrics = _synthetic_sensor(options.catalogue, options.fabrics,
                                            cache_dir=options.cache_dir,
                                            use_cache=options.use_cache)
    torch.set_num_threads(options.threads)
    weights = str(options.imagenet_weights) if options.imagenet_weights is not None else None
    _load_weights_once(models, {"imagenet": weights, "trunk": options.trunk})
    rows, cols = settings.input_size
    legacy = Path(options.out) / LEGACY_ROBOT_DIR / "classify" / "fig2_classify.tsv"
    if legacy.exists():  # begun by an earlier version: continued where it is
        target = legacy
    else:
        target = ensure_robot_derivative(options.out) / "classify" / "fig2_classify.tsv"
    record = _earlier_classify_runs(target, _classify_key(args, settings, fabrics))
    done = set(zip(record["model"], record["run"].astype(int), strict=True))
    todo = sum((m, r) not in done for m in models for r in range(settings.runs))
    if done:
        print(f"classify: {len(done)} runs already in {target}; {todo} to go")
    bar = tqdm(total=todo, desc="classify", unit="run", disable=not options.progress)

    def write(part: pd.DataFrame) -> None:  # every finished run is on disk before the next
        nonlocal record
        record = pd.concat([record, part], ignore_index=True) if len(record) else part
        atomic_write_text(target, record.to_csv(sep="\t", index=False, lineterminator="\n"))
        bar.update(1)

    def progress(step: int, accuracy: float) -> None:
        bar.set_postfix_str(f"step {step}, validation {100 * accuracy:.1f}%")

    run_classification(sensor, fabrics, models, settings, imagenet_weights=weights,
                       trunk=options.trunk, skip=done, on_run=write,
                       checkpoints=target.parent / "checkpoints", on_eval=progress)
    bar.close()
    record = record[record["model"].isin(models) & (record["run"] < settings.runs)]
    final = _final_accuracy(record)
    length = (f"{settings.steps} steps" if settings.patience is None else
              f"until the validation accuracy plateaus ({settings.patience} evaluations "
              f"without a gain; at most {settings.steps} steps)")
    print(f"classify: {len(fabrics)} fabrics, {settings.train_per_fabric} training and "
          f"{settings.val_per_fabric} validation touches each, {length}, "
          f"input {rows}x{cols} -> {target}")
    for row in final.itertuples(index=False):
        print(f"  {row.model:18s} validation {100 * row.val_mean:5.1f}% ± {100 * row.val_sd:4.1f} "
              f"(training {100 * row.train_mean:5.1f}%), {row.runs} runs")
    return 0
