"""Leave-one-family-out: the active task on fabrics of a family no trunk saw.

Run:  PYTHONPATH=. python benchmarks/bench_lofo_active.py --trunks DIR
          [--families woven,knit,pile,nonwoven,mesh] [--trials 100]
          [--representations random,tactile,filterbank] [--workers 2]
          [--work benchmarks/results/lofo-active] [--table TRIALS.tsv] [--posteriors]
          [--touch-counts]

For each held-out family X:

1. ``--fabrics`` (8) random fabrics of X's structures (seed ``--seed + 2``: neither
   the pretraining fabrics, seed 0, nor the probe's, seed 1) are rendered at
   ``--touches`` (24) random poses each and written as a replay data set
   (:func:`robot.sensors.replay_export.write_synthetic_dataset`), the format of a lab's
   recordings and of the hidden check set;
2. ``--trials`` random layouts of those fabrics are played through the replay sensor
   by every strategy (YOTO at 5 touches, the others to the largest budget, read at
   each budget of ``--budgets``) with every representation:

   - ``random``: the random Inception-S trunk, batch norm calibrated per trial (the
     default before issue 11);
   - ``tactile``: the SimCLR trunk pretrained *without X*, read from
     ``--trunks``/``simclr-bg-without-X-300-s0.pt`` (``benchmarks/bench_representations.py``
     writes them; the shipped ``tactile-v1`` is the same recipe on every family);
   - ``tactile-<name>`` (``tactile-aug``, ``tactile-16x8``...): another recipe's trunk
     without X, the one ``--trunks``/``simclr-bg-<name>-without-X-<steps>-s0.pt``
     (``bench_representations.py --augment [KINDS]`` or ``--tag=-<name>``);
   - ``plda``: the ``tactile`` trunk with the ``plda`` learner (``model.name: plda``: exact
     Bayesian few-shot inference under the trunk's fabric prior,
     ``--trunks``/``simclr-bg-without-X-300-s0.prior.npz``, which
     ``bench_plda_priors.py`` learns without X); ``plda-adaptive`` and ``plda-tempered``
     the same trunk and prior with those learners;
   - ``filterbank``: the fixed Gabor-energy statistics (``model.name: filterbank``);
   - ``paper``: the paper's algorithm (every layer trained), about 30x the compute.

Every representation and strategy meets the same layouts with the same trial seeds.
Each finished trial's rows are appended (fsynced) to ``--work``/trials.tsv and a rerun
skips them; jobs run in rounds of ``--block`` trials over every cell, so a run stopped
early has about as many trials in every cell. The standard error is a jackknife over the
family's fabrics (:func:`robot.training.probe.fabric_jackknife_se`): the trials share 8 fabrics.
"""

from __future__ import annotations

import argparse
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import torch

from benchmarks._trials import play
from benchmarks._tsv import append_rows, read_rows
from robot.execution.driver import TRIAL_THREADS
from robot.fabrics.catalogue import FAMILIES, Catalogue
from robot.fabrics.sampler import random_catalogue
from robot.model.learner import LearnerSettings
from robot.runs.plan import random_layouts
from robot.runs.trial import Layout
from robot.sensors.replay import ReplaySensor
from robot.sensors.replay_export import write_synthetic_dataset
from robot.training.probe import fabric_jackknife_se

FIELDS = ["family", "representation", "strategy", "trial", "budget", "correct", "reference",
          "comparisons", "round0_s", "round_s", "seconds"]
REFERENCE_FIELDS = [*FIELDS, "reference_touches"]
"""The fields with ``--reference-touches``: the touches of object 0 within each budget."""
POSTERIOR_FIELDS = ["p_1", "p_2", "p_3", "p_4"]
"""Added with ``--posteriors``: the recorded match posterior at each budget (calibration)."""
COUNT_FIELDS = ["t_1", "t_2", "t_3", "t_4"]
"""Added with ``--touch-counts``: each comparison's touches within each budget."""


def settings_for(representation: str, family: str, trunks: Path) -> LearnerSettings:
    """The learner settings of one representation when ``family`` is held out."""
    base = LearnerSettings(weights=None)
    if representation == "random":
        return base
    if representation == "tactile":
        return base.model_copy(update={
            "weights": str(trunks / f"simclr-bg-without-{family}-300-s0.pt")})
    if representation.startswith("tactile-"):
        pattern = f"simclr-bg-{representation.removeprefix('tactile-')}-without-{family}-*-s0.pt"
        found = sorted(trunks.glob(pattern))
        if len(found) != 1:
            raise SystemExit(f"--trunks {trunks}: {len(found)} files {pattern}, not one")
        return base.model_copy(update={"weights": str(found[0])})
    if representation in ("plda", "plda-adaptive", "plda-tempered"):
        return LearnerSettings(name=representation, weights=str(
            trunks / f"simclr-bg-without-{family}-300-s0.pt"))
    if representation == "filterbank":
        return base.model_copy(update={"name": "filterbank"})
    if representation == "paper":
        return base.model_copy(update={"train_layers": "all"})
    raise SystemExit(f"--representations: unknown {representation!r} "
                     "(random, tactile, tactile-<name>, plda, plda-adaptive, plda-tempered, "
                     "filterbank, paper)")


_SENSORS: dict[str, ReplaySensor] = {}


def one_trial(folder: str, settings: LearnerSettings, layout: Layout, strategy: str,
              budgets: list[int], seed: int) -> dict:
    """Play one trial; its correctness at each budget and its decision latencies."""
    torch.set_num_threads(TRIAL_THREADS)
    sensor = _SENSORS.setdefault(folder, ReplaySensor(folder))
    result = play(layout, strategy, budgets, settings, sensor, seed)
    later = result.pop("later_s")
    result.setdefault("reference_touches", [1] * len(budgets))
    return dict(result, round_s=float(np.median(later)) if later else 0.0)


def held_out_set(work: Path, family: str, fabrics: int, touches: int, seed: int) -> Path:
    """The held-out family's replay data set (rendered once, then reused)."""
    folder = work / f"{family}-{fabrics}x{touches}-s{seed}"
    if not folder.exists():
        started = time.perf_counter()
        structures = list(FAMILIES[family])
        drawn = random_catalogue(structures, -(-fabrics // len(structures)), seed)
        by_structure = [[f for f in drawn if f.startswith(s)] for s in structures]
        chosen = [group[i] for i in range(len(drawn)) for group in by_structure
                  if i < len(group)][:fabrics]  # round-robin over the structures
        catalogue = Catalogue([drawn[f] for f in chosen], drawn.render,
                            name=f"{family}-held-out-{seed}")
        write_synthetic_dataset(catalogue, folder, touches_per_fabric=touches, seed=seed)
        print(f"{family}: rendered {len(catalogue)} fabrics x {touches} touches in "
              f"{time.perf_counter() - started:.0f} s -> {folder}", flush=True)
    return folder


def report(rows: list[dict[str, str]]) -> list[dict]:
    """Accuracy per (family, representation, strategy, budget) with its jackknife SE."""
    cells: dict[tuple, list[tuple[int, set]]] = {}
    for r in rows:
        key = (r["family"], r["representation"], r["strategy"], int(r["budget"]))
        cells.setdefault(key, []).append(
            (int(r["correct"]), set(r["comparisons"].split(","))))
    out = []
    for (family, rep, strategy, budget), hits in sorted(cells.items()):
        correct = [h for h, _ in hits]
        se = fabric_jackknife_se(correct, [f for _, f in hits]) if len(hits) > 1 else np.nan
        out.append({"family": family, "representation": rep, "strategy": strategy,
                    "budget": budget, "trials": len(hits), "accuracy": float(np.mean(correct)),
                    "se": se})
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--representations", default="random,tactile,filterbank")
    parser.add_argument("--strategies", default="yoto,random,variance,entropy,toptwo",
                        help="names, or name:key=value;... (e.g. eig:reference=choose)")
    parser.add_argument("--reference-touches", action="store_true",
                        help="add a reference_touches column (a new table: its header differs)")
    parser.add_argument("--posteriors", action="store_true",
                        help="add p_1..p_4, the recorded match posterior (a new table)")
    parser.add_argument("--touch-counts", action="store_true",
                        help="add t_1..t_4, each comparison's touches within the budget "
                             "(a new table)")
    parser.add_argument("--budgets", default="9,15", help="budgets of the active strategies")
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--block", type=int, default=10, help="trials per cell per round")
    parser.add_argument("--fabrics", type=int, default=8)
    parser.add_argument("--touches", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--trunks", type=Path, default=Path("benchmarks/results/representations"))
    parser.add_argument("--work", type=Path, default=Path("benchmarks/results/lofo-active"))
    parser.add_argument("--table", type=Path,
                        help="the trials file (default: --work/trials.tsv; another one keeps "
                             "another header beside the held-out data sets)")
    args = parser.parse_args()
    budgets = [int(b) for b in args.budgets.split(",")]
    families = args.families.split(",")
    representations = args.representations.split(",")
    strategies = args.strategies.split(",")
    table = args.table or args.work / "trials.tsv"
    done = {(r["family"], r["representation"], r["strategy"], int(r["trial"]))
            for r in read_rows(table)}
    folders = {f: str(held_out_set(args.work, f, args.fabrics, args.touches, args.seed + 2))
               for f in families}
    layouts = {f: random_layouts(sorted(ReplaySensor(folders[f]).fabrics), args.trials,
                                 args.seed) for f in families}
    jobs = []
    for start in range(0, args.trials, args.block):
        for family in families:
            for rep in representations:
                settings = settings_for(rep, family, args.trunks)
                for strategy in strategies:
                    for layout in layouts[family][start:start + args.block]:
                        if (family, rep, strategy, layout.trial) not in done:
                            jobs.append((family, rep, strategy, layout, settings))
    print(f"{len(jobs)} trials to run ({len(done)} already in {table})", flush=True)

    def record(job: tuple, result: dict) -> None:
        family, rep, strategy, layout, _ = job
        trial_budgets = [5] if strategy == "yoto" else budgets
        fields = REFERENCE_FIELDS if args.reference_touches else FIELDS
        if args.posteriors:
            fields = [*fields, *POSTERIOR_FIELDS]
        if args.touch_counts:
            fields = [*fields, *COUNT_FIELDS]
        append_rows(table, fields, [{k: row[k] for k in fields} for row in [
            {"family": family, "representation": rep, "strategy": strategy,
             "trial": layout.trial, "budget": b, "correct": c, "reference": layout.reference,
             "comparisons": ",".join(layout.comparisons),
             "round0_s": round(result["round0_s"], 3), "round_s": round(result["round_s"], 3),
             "seconds": round(result["seconds"], 2), "reference_touches": n_ref,
             **{f"p_{i + 1}": round(float(p), 6) for i, p in enumerate(posterior)},
             **{f"t_{i + 1}": n for i, n in enumerate(counts)}}
            for b, c, n_ref, posterior, counts in zip(
                trial_budgets, result["correct"], result["reference_touches"],
                result["posteriors"], result["comparison_touches"], strict=True)]])

    def submit_args(job: tuple) -> tuple:
        family, _, strategy, layout, settings = job
        return (folders[family], settings, layout, strategy,
                [5] if strategy == "yoto" else budgets, args.seed)

    started = time.perf_counter()
    if args.workers <= 1:
        for n, job in enumerate(jobs, 1):
            record(job, one_trial(*submit_args(job)))
            if n % 50 == 0:
                print(f"{n}/{len(jobs)} trials, {time.perf_counter() - started:.0f} s", flush=True)
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(args.workers, mp_context=context) as pool:
            futures = {pool.submit(one_trial, *submit_args(job)): job for job in jobs}
            for n, future in enumerate(as_completed(futures), 1):
                record(futures[future], future.result())
                if n % 50 == 0:
                    print(f"{n}/{len(jobs)} trials, {time.perf_counter() - started:.0f} s",
                          flush=True)
    summary = report(read_rows(table))
    append_summary = (args.work / "summary.tsv" if args.table is None
                      else table.with_name(table.stem + "-summary.tsv"))
    append_summary.unlink(missing_ok=True)
    append_rows(append_summary, list(summary[0]), summary)
    print("| family | representation | strategy | budget | trials | accuracy (SE) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for s in summary:
        print(f"| {s['family']} | {s['representation']} | {s['strategy']} | {s['budget']} | "
              f"{s['trials']} | {s['accuracy']:.3f} ({s['se']:.3f}) |")


if __name__ == "__main__":
    main()
